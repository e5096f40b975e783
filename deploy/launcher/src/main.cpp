// toro_launch: starts the toro-standup processes of a deploy profile, relays and logs their output,
// stops them cleanly and fails loudly when one dies. See deploy/profiles/README.md.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "toro_launch/profile.hpp"
#include "toro_launch/supervisor.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace toro::launch;

fs::path launcherDir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : self.parent_path();
}

std::string utcTimestamp() {
  const std::time_t now = std::time(nullptr);
  std::tm t{};
  gmtime_r(&now, &t);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &t);
  return buf;
}

std::map<std::string, std::string> environment() {
  std::map<std::string, std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    const size_t eq = entry.find('=');
    if (eq != std::string::npos) env[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  return env;
}

// Quotes a word for a POSIX shell when it needs it, so dry-run lines can be pasted.
std::string shellQuote(const std::string& s) {
  if (!s.empty() &&
      s.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-+=/.,:@%") ==
          std::string::npos) {
    return s;
  }
  std::string o = "'";
  for (const char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

void printDryRun(const ResolvedLaunch& r) {
  std::cout << "# toro_launch dry run: nothing is started\n"
            << "# profile: " << r.profile_file.string() << "\n"
            << "# run dir: " << r.run_dir.string() << " (not created)\n"
            << "# bin dir: " << r.bin_dir.string() << "\n"
            << "# variables:";
  for (const auto& [k, v] : r.variables) std::cout << " " << k << "=" << shellQuote(v);
  std::cout << "\n# environment of every process:\n";
  for (const auto& [k, v] : r.env) std::cout << k << "=" << shellQuote(v) << "\n";
  std::cout << "# processes in start order:\n";
  for (const auto& p : r.processes) {
    std::cout << "[" << p.name << "]";
    for (const auto& [k, v] : p.env) std::cout << " " << k << "=" << shellQuote(v);
    for (const auto& a : p.argv) std::cout << " " << shellQuote(a);
    std::cout << "\n#   role=" << (p.role == Role::kMain ? "main" : "service")
              << " start_delay_ms=" << p.start_delay_ms << " stop_timeout_ms=" << p.stop_timeout_ms
              << " restart=" << (p.restart == RestartPolicy::kOnFailure ? "on-failure" : "never");
    if (p.restart == RestartPolicy::kOnFailure) {
      std::cout << " max_restarts=" << p.max_restarts << " restart_delay_ms=" << p.restart_delay_ms;
    }
    if (p.scheduling) {
      std::cout << " scheduling=" << schedPolicyName(p.scheduling->policy);
      if (p.scheduling->policy == SchedPolicy::kFifo) std::cout << ":" << p.scheduling->priority;
      if (!p.scheduling->cpus.empty()) {
        std::cout << " cpus=";
        for (size_t i = 0; i < p.scheduling->cpus.size(); ++i)
          std::cout << (i ? "," : "") << p.scheduling->cpus[i];
      }
      if (p.scheduling->mlockall) std::cout << " mlockall";
    }
    if (!p.exe_found) std::cout << "  NOT FOUND: " << p.exe.string();
    std::cout << "\n";
  }
  for (const auto& s : r.skipped) std::cout << "# skipped " << s.name << ": " << s.reason << "\n";
  if (!r.security_dir.empty()) {
    std::cout << "# DDS Security: credentials in " << r.security_dir.string() << ", made by "
              << (r.security_setup.empty() ? std::string("(nothing)") : r.security_setup.string()) << "\n";
  }
}

// security=on: runs the (idempotent) credentials script on the security folder, then checks that every
// process has its identity folder there. Returns an error message, empty when the run may start.
std::string prepareSecurity(const ResolvedLaunch& launch) {
  if (launch.security_dir.empty()) return "";
  if (!launch.security_setup.empty()) {
    std::printf("[toro_launch] DDS Security: %s %s\n", launch.security_setup.c_str(),
                launch.security_dir.c_str());
    std::fflush(stdout);
    // The launcher blocks its stop signals (they are read from a signalfd): the script gets a clean mask.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attr, &none);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
    const std::string script = launch.security_setup.string(), dir = launch.security_dir.string();
    char* args[] = {const_cast<char*>(script.c_str()), const_cast<char*>(dir.c_str()), nullptr};
    pid_t pid = -1;
    const int err = posix_spawn(&pid, script.c_str(), nullptr, &attr, args, environ);
    posix_spawnattr_destroy(&attr);
    if (err != 0) return "security_setup " + script + ": cannot run it: " + std::strerror(err);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      return "security_setup " + script + " " + dir + " failed (" +
             (WIFEXITED(status) ? "exit code " + std::to_string(WEXITSTATUS(status))
                                : std::string("signal")) +
             "); nothing was started";
    }
  }
  for (const auto& p : launch.processes) {
    if (!fs::is_directory(launch.security_dir / p.name)) {
      return "security=on: process '" + p.name + "' has no DDS Security identity " +
             (launch.security_dir / p.name).string() +
             " (deploy/security/make_security.sh makes the stack's identities; see "
             "deploy/security/README.md)";
    }
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  // First, so that a Ctrl-C during start-up is queued for the supervisor instead of killing us.
  const int signal_fd = blockLauncherSignals();
  if (signal_fd < 0) {
    std::fprintf(stderr, "toro_launch: error: cannot set up signal handling: %s\n", std::strerror(errno));
    return kExitFailed;
  }

  CLI::App app{
      "toro_launch: start, supervise and stop the toro-standup processes of a deploy profile.\n"
      "Exit codes: 0 run ended cleanly, 1 a process failed, 2 bad input, 130 interrupted."};
  std::string profile_path;
  std::vector<std::string> sets;
  std::string bridge, mode, scenario, ticks, domain, run_dir, bin_dir;
  std::vector<std::string> restart;
  bool dry_run = false;
  app.add_option("--profile", profile_path, "Deploy profile (YAML), e.g. deploy/profiles/toro.yaml")
      ->required();
  app.add_option("--set", sets, "Set a profile variable: key=value (repeatable)");
  app.add_option("--bridge", bridge, "Shortcut for --set bridge=VALUE (sim|can in toro.yaml)");
  app.add_option("--mode", mode, "Shortcut for --set mode=VALUE (lockstep|realtime)");
  app.add_option("--scenario", scenario, "Shortcut for --set scenario=VALUE (name or file)");
  app.add_option("--ticks", ticks,
                 "Shortcut for --set ticks=N (bridge stops after N ticks; 0 = until signalled)");
  app.add_option("--domain", domain,
                 "Shortcut for --set domain=D (DDS domain; default $TORO_DOMAIN_ID or 0)");
  app.add_option("--run-dir", run_dir,
                 "Run folder (default from the profile's run_dir, under the current directory)");
  app.add_option("--bin-dir", bin_dir,
                 "Where bare exe names are looked up (default: the launcher's own directory)");
  app.add_option("--restart", restart, "Restart this process on failure (policy on-failure; repeatable)");
  app.add_flag("--dry-run", dry_run, "Print the resolved command lines and environment, start nothing");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitBadInput;
  }

  try {
    const Profile profile = loadProfile(profile_path);
    LaunchOptions options;
    for (const auto& s : sets) {
      const size_t eq = s.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw ProfileError("--set " + s + ": expected key=value");
      }
      options.assignments.push_back({s.substr(0, eq), s.substr(eq + 1), "--set " + s});
    }
    const std::pair<const char*, std::string*> shortcuts[] = {{"bridge", &bridge},
                                                              {"mode", &mode},
                                                              {"scenario", &scenario},
                                                              {"ticks", &ticks},
                                                              {"domain", &domain}};
    for (const auto& [key, value] : shortcuts) {
      if (app.count(std::string("--") + key) > 0) {
        options.assignments.push_back({key, *value, std::string("--") + key + " " + *value});
      }
    }
    if (!run_dir.empty()) options.run_dir = run_dir;
    options.bin_dir = bin_dir.empty() ? launcherDir() : fs::absolute(bin_dir).lexically_normal();
    if (!fs::is_directory(options.bin_dir)) {
      throw ProfileError("--bin-dir " + options.bin_dir.string() + ": not a directory");
    }
    options.force_restart = restart;
    options.utc_timestamp = utcTimestamp();

    const ResolvedLaunch launch = resolveLaunch(profile, options, environment());
    for (const auto& w : launch.warnings) std::fprintf(stderr, "toro_launch: warning: %s\n", w.c_str());
    bool missing = false;
    for (const auto& p : launch.processes) {
      if (!p.exe_found) {
        std::fprintf(stderr,
                     "toro_launch: error: %s: process '%s': executable %s not found or not executable%s\n",
                     profile.file.c_str(), p.name.c_str(), p.exe.c_str(),
                     bin_dir.empty() ? " (looked in the launcher's directory; use --bin-dir)" : "");
        missing = true;
      }
    }
    if (dry_run) {
      printDryRun(launch);
      return missing ? kExitBadInput : kExitClean;
    }
    if (missing) return kExitBadInput;
    if (const std::string err = prepareSecurity(launch); !err.empty()) {
      std::fprintf(stderr, "toro_launch: error: %s\n", err.c_str());
      return kExitBadInput;
    }
    std::fflush(stdout);
    return runLaunch(launch, std::vector<std::string>(argv, argv + argc), signal_fd);
  } catch (const ProfileError& e) {
    std::fprintf(stderr, "toro_launch: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "toro_launch: error: %s\n", e.what());
    return kExitBadInput;
  }
}
