// The process supervisor behind toro_launch: starts the resolved processes of a profile, relays and
// logs their output, restarts or stops them, and records the run. Single-threaded: one poll() loop
// over the children's output pipes and a signalfd, with timers for start delays, restart delays
// and stop timeouts (no busy waiting).
#pragma once

#include <string>
#include <vector>

#include "toro_launch/profile.hpp"

namespace toro::launch {

// Exit codes of toro_launch.
inline constexpr int kExitClean = 0;          // the main process exited 0 (or every process ended cleanly)
inline constexpr int kExitFailed = 1;         // a process died unexpectedly or did not stop cleanly
inline constexpr int kExitBadInput = 2;       // bad command line, profile, value or run dir
inline constexpr int kExitInterrupted = 130;  // SIGINT/SIGTERM/SIGHUP; children were still stopped

// Blocks SIGINT, SIGTERM, SIGHUP and SIGCHLD and returns a signalfd that reports them; ignores
// SIGPIPE. Call first thing in main() so that an early Ctrl-C is not lost. Children get the default
// dispositions and an empty mask back. Returns -1 (errno set) on failure.
int blockLauncherSignals();

// "exit code 3", "signal SIGSEGV (core dumped)", ... for a waitpid() status.
std::string describeWaitStatus(int status);

// Runs the launch to completion and returns the launcher's exit code. `signal_fd` comes from
// block_launcher_signals(); `launcher_argv` is recorded in launch.json. Creates the run folder:
//   <run_dir>/launch.json, logs/<name>.log, logs/toro_launch.log, pids/<name>.pid, pids/toro_launch.pid
// Prints every child line on stdout as "[name] line" and its own messages as "[toro_launch] ...";
// the failure message (naming the process and how it died) also goes to stderr.
int runLaunch(const ResolvedLaunch& launch, const std::vector<std::string>& launcher_argv, int signal_fd);

}  // namespace toro::launch
