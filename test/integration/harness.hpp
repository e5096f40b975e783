#pragma once
// Helpers for tests that run the real executables: spawning the deploy launcher, reading the run folder,
// watching ProcessHealth on the test's own DDS domain.
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "toro/core/json_number.hpp"

namespace toro::test {

/// A child process (the launcher) in its own process group.
class Child {
 public:
  Child(const std::string& exe, const std::vector<std::string>& args, const std::string& log_path);
  ~Child();  // kills the group if still running
  pid_t pid() const { return pid_; }
  /// Waits for exit up to `timeout`; returns the exit code, 128+signal, or nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  void signal(int sig);

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
};

/// A unique domain id per test process (so tests can run in parallel with each other and with a demo).
int uniqueDomain(int salt);
/// A fresh folder under the gtest temp dir; removed when the test program ends with every test passed,
/// kept (and named on stderr) after a failure or with TORO_KEEP_TEST_RUNS=1.
std::string freshDir(const std::string& name);
std::string readFile(const std::string& path);
bool processAlive(pid_t pid);
std::optional<pid_t> readPid(const std::string& path);
/// A campaign's knob: the number in environment variable `name`, nullopt when unset or empty. A value
/// that is not a finite number within [min, max] fails the test (naming the variable) and gives nullopt.
std::optional<double> envNumber(const char* name, double min, double max);

/// The shipped lockstep's command delay [ticks] (lockstep_command_delay, toro/bridge/core.hpp): the step
/// of tick k applies the command of tick k - delay, so a lockstep run of N ticks takes N - delay commands
/// (the answer to its last state would drive a step the run does not take).
constexpr std::uint64_t kLockstepCommandDelay = 1;

/// Counters of one topic from a health/<process>.json report.
struct TopicCounters {
  std::uint64_t samples = 0;
  std::uint64_t deadline_missed = 0;
};
struct HealthReport {
  bool found = false;
  std::string state;
  std::uint64_t safe_reason = 0, last_tick = 0, ticks_processed = 0;
  std::map<std::string, TopicCounters> readers, writers;  // by topic
  std::string message;
};
HealthReport readHealthReport(const std::string& run_dir, const std::string& process);

/// A CSV recording (header + numeric rows) read whole: columns by name.
struct Recording {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  /// Column index of `name`, -1 when absent.
  int col(const std::string& name) const;
  /// Value of column `name` in row `row` (NaN when the column is absent).
  double at(std::size_t row, const std::string& name) const;
};
Recording readRecording(const std::string& path);
/// The row of each tick in `rec`'s "tick" column (empty without one); the one tick -> row map of the tests.
std::map<long long, std::size_t> rowOfTick(const Recording& rec);
/// Appends to `into` the columns of `from` whose names start with `prefix`, matched by the "tick"
/// column of both (NaN where `from` has no row for a tick). Returns the number of rows matched. For
/// CAN runs: hw_bridge's bridge.csv + the drive emulator's ground_truth.csv.
std::size_t joinByTick(Recording& into, const Recording& from, const std::string& prefix);

/// toro/core/json_number.hpp: the number after "key": in a JSON text.
using toro::jsonNumber;

/// Writes to `path` a copy of deploy/qos/toro_qos.xml whose 10 ms realtime deadlines are `deadline_ns`
/// (relaxed supervision for tests on a shared machine). Returns how many deadlines were replaced.
int writeQosWithRealtimeDeadline(const std::string& path, long long deadline_ns);

/// A run of the whole chain started by the launcher, with its recordings read back.
struct ChainRun {
  std::string dir;
  Recording bridge, wbc, estimator, timing;
  Recording hw, truth;     // CAN runs: hw_bridge.csv and the drive emulator's ground_truth.csv
  Recording planner, cam;  // dcm_planner's planner.csv, cam_optimizer's cam.csv (when written)
  std::string summary;
};
/// Runs the chain on the Bullet plant (launcher, toro_report) in `mode` for `ticks` and reads the run
/// folder. `extra` are more launcher arguments. Failures are reported with gtest's EXPECT_*.
ChainRun runChain(const std::string& name, int domain_salt, const std::string& scenario, int ticks,
                  const std::vector<std::string>& extra = {}, const std::string& mode = "lockstep",
                  std::chrono::seconds timeout = std::chrono::seconds(300));

std::string launcherExe();
std::string binDir();
std::string repoDir();

}  // namespace toro::test
