// End-to-end tests of the toro_launch executable with launch_fake_service children.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "toro/testing/errors.hpp"
#include "toro/testing/files.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

const fs::path kLaunch = TORO_LAUNCH_EXE;
const fs::path kFake = TORO_FAKE_SERVICE_EXE;
const fs::path kProfiles = TORO_LAUNCH_TEST_PROFILES;
const fs::path kToroProfile = fs::path(TORO_DEPLOY_PROFILES) / "toro.yaml";

using toro::testing::expectMentions;
using toro::testing::readText;
using toro::testing::TempDir;

bool contains(const std::string& hay, const std::string& needle) {
  return hay.find(needle) != std::string::npos;
}

bool pidAlive(pid_t pid) {
  return ::kill(pid, 0) == 0 || errno != ESRCH;
}

// A running toro_launch with its stdout and stderr captured.
class Launcher {
 public:
  // `prefix` (e.g. setpriv ... --) runs the launcher through another program.
  explicit Launcher(std::vector<std::string> args, const std::optional<fs::path>& cwd = std::nullopt,
                    std::vector<std::string> extra_env = {}, std::vector<std::string> prefix = {}) {
    int out[2];
    int err[2];
    EXPECT_EQ(pipe2(out, O_CLOEXEC), 0);
    EXPECT_EQ(pipe2(err, O_CLOEXEC), 0);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    posix_spawn_file_actions_adddup2(&fa, err[1], 2);
    if (cwd) posix_spawn_file_actions_addchdir_np(&fa, cwd->c_str());
    args.insert(args.begin(), kLaunch.string());
    args.insert(args.begin(), prefix.begin(), prefix.end());
    const std::string exe = args.front();
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::vector<std::string> env;
    for (char** e = environ; *e; ++e) {
      if (std::string(*e).rfind("TORO_DOMAIN_ID=", 0) != 0) env.emplace_back(*e);
    }
    env.insert(env.end(), extra_env.begin(), extra_env.end());
    std::vector<char*> envp;
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    EXPECT_EQ(posix_spawn(&pid_, exe.c_str(), &fa, nullptr, argv.data(), envp.data()), 0);
    posix_spawn_file_actions_destroy(&fa);
    ::close(out[1]);
    ::close(err[1]);
    out_fd_ = out[0];
    err_fd_ = err[0];
  }

  ~Launcher() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) ::close(out_fd_);
    if (err_fd_ >= 0) ::close(err_fd_);
  }

  pid_t pid() const { return pid_; }

  // Reads output until the launcher exits (or `timeout` passes: then it is killed and -1 returned).
  int wait(std::chrono::seconds timeout = std::chrono::seconds(20)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (out_fd_ >= 0 || err_fd_ >= 0) {
      std::vector<pollfd> p;
      if (out_fd_ >= 0) p.push_back({out_fd_, POLLIN, 0});
      if (err_fd_ >= 0) p.push_back({err_fd_, POLLIN, 0});
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        ::kill(pid_, SIGKILL);
        break;
      }
      ::poll(p.data(), p.size(), static_cast<int>(left.count()));
      pump(out_fd_, out_);
      pump(err_fd_, err_);
    }
    int status = 0;
    waitpid(pid_, &status, 0);
    exited_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  const std::string& out() const { return out_; }
  const std::string& err() const { return err_; }

 private:
  static void pump(int& fd, std::string& sink) {
    if (fd < 0) return;
    pollfd p{fd, POLLIN, 0};
    while (::poll(&p, 1, 0) > 0) {
      char buf[4096];
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n <= 0) {
        ::close(fd);
        fd = -1;
        return;
      }
      sink.append(buf, static_cast<size_t>(n));
    }
  }

  pid_t pid_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  bool exited_ = false;
  std::string out_;
  std::string err_;
};

// The launcher arguments that run `profile` with the fake service in `run_dir`, then `more`.
std::vector<std::string> profileArgs(const fs::path& profile, const fs::path& run_dir,
                                     std::vector<std::string> more = {}) {
  std::vector<std::string> a{"--profile", profile.string(), "--bin-dir", kFake.parent_path().string(),
                             "--run-dir", run_dir.string()};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

std::vector<std::string> systemArgs(const fs::path& run_dir, std::vector<std::string> more = {}) {
  return profileArgs(kProfiles / "system.yaml", run_dir, std::move(more));
}

pid_t readPid(const fs::path& file) {
  std::ifstream f(file);
  pid_t pid = -1;
  f >> pid;
  return pid;
}

// Waits (up to 10 s) until `file` contains `text`, e.g. a service's first line: by then it has
// installed its signal handlers.
bool waitForText(const fs::path& file, const std::string& text) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!contains(readText(file), text)) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// The system profile in a fresh folder, run until a signal ends it (mode realtime disables sim_main).
struct RunUntilSignalled {
  TempDir tmp;
  fs::path run = tmp.path() / "run";
  Launcher launcher{systemArgs(run, {"--mode", "realtime"})};
  // Whether alpha and beta have printed their first line (by then they have installed their signal
  // handlers).
  ::testing::AssertionResult started() const {
    for (const std::string p : {"alpha", "beta"}) {
      if (!waitForText(run / "logs" / (p + ".log"), p + " start 1"))
        return ::testing::AssertionFailure() << p << " did not start";
    }
    return ::testing::AssertionSuccess();
  }
};

// All pids that launch.json recorded for any run of any process.
std::vector<pid_t> recordedPids(const fs::path& run_dir) {
  const std::string json = readText(run_dir / "launch.json");
  std::vector<pid_t> pids;
  static const std::regex kRe("\\{\"pid\": (\\d+), \"start\"");
  for (std::sregex_iterator it(json.begin(), json.end(), kRe), end; it != end; ++it)
    pids.push_back(std::stoi((*it)[1]));
  return pids;
}

// The system profile for `ticks` ticks with beta crashing at its tick 3, then `more`.
std::vector<std::string> betaCrashArgs(const fs::path& run_dir, const std::string& ticks,
                                       const std::vector<std::string>& more) {
  std::vector<std::string> a{"--ticks", ticks, "--set", "beta_crash_at=3"};
  a.insert(a.end(), more.begin(), more.end());
  return systemArgs(run_dir, std::move(a));
}

std::vector<std::string> schedArgs(const fs::path& run_dir, std::vector<std::string> more = {}) {
  return profileArgs(kProfiles / "sched.yaml", run_dir, std::move(more));
}

// Whether this test process may give a child SCHED_FIFO (root, CAP_SYS_NICE or RLIMIT_RTPRIO).
bool fifoPermitted() {
  const pid_t pid = fork();
  if (pid == 0) {
    sched_param param{};
    param.sched_priority = 1;
    _exit(sched_setscheduler(0, SCHED_FIFO, &param) == 0 ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

std::vector<int> affinityOf(pid_t pid) {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(pid, sizeof set, &set) != 0) return cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
  return cpus;
}

std::string cpusText(const std::vector<int>& cpus) {
  std::string o;
  for (const int c : cpus) {
    if (!o.empty()) o += ',';
    o += std::to_string(c);
  }
  return o;
}

// The "policy" line of /proc/<pid>/sched (1 = SCHED_FIFO, 0 = SCHED_OTHER), -1 if unreadable.
int procSchedPolicy(pid_t pid) {
  const std::string text = readText("/proc/" + std::to_string(pid) + "/sched");
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(R"(\npolicy\s*:\s*(\d+))"))) return -1;
  return std::stoi(m[1]);
}

}  // namespace

TEST(Launcher, CleanRunEndsWhenMainExitsAndKeepsPrefixedLogs) {
  TempDir tmp;
  const fs::path run = tmp.path() / "nested" / "run";
  Launcher l(systemArgs(run, {"--ticks", "40", "--domain", "17"}));
  ASSERT_EQ(l.wait(), 0) << l.out() << l.err();
  const std::string& out = l.out();
  expectMentions(out, {"[alpha] alpha start 1 pid=", "[beta] beta says hello on stderr",
                       "[sim_main] sim_main done after 40 ticks", "[alpha] alpha stopping on SIGINT",
                       "[beta] beta stopping on SIGINT"});
  EXPECT_FALSE(contains(out, "[can_only]")) << out;
  // Environment and substitution reach the children.
  const std::string qos = (kProfiles / "qos" / "test_qos.xml").string();
  EXPECT_TRUE(contains(out, "[alpha] env TORO_DOMAIN_ID=17 TORO_RUN_DIR=" + run.string() +
                                " FASTRTPS_DEFAULT_PROFILES_FILE=" + qos +
                                " FAKE_EXTRA=alpha-stand-lockstep"))
      << out;
  EXPECT_TRUE(contains(out, "[beta] env TORO_DOMAIN_ID=17 TORO_RUN_DIR=" + run.string() +
                                " FASTRTPS_DEFAULT_PROFILES_FILE=" + qos + " FAKE_EXTRA=common-stand"))
      << out;
  EXPECT_TRUE(contains(out, "[sim_main] sim_main start 1 pid=")) << out;
  EXPECT_TRUE(contains(out, "domain=17 mode=lockstep scenario=stand config= ticks=40")) << out;
  // Reverse start order on stop: beta (started second) before alpha.
  const size_t beta_stop = out.find("[toro_launch] stopping beta");
  const size_t alpha_stop = out.find("[toro_launch] stopping alpha");
  ASSERT_NE(beta_stop, std::string::npos);
  ASSERT_NE(alpha_stop, std::string::npos);
  EXPECT_LT(beta_stop, alpha_stop);

  // Run folder: one timestamped log per process, launch.json, no stale pid files.
  const std::string alpha_log = readText(run / "logs" / "alpha.log");
  EXPECT_TRUE(std::regex_search(
      alpha_log, std::regex(R"(\n?\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z alpha start 1 pid=)")))
      << alpha_log;
  EXPECT_TRUE(std::regex_search(readText(run / "logs" / "beta.log"),
                                std::regex(R"(\d\d\.\d{3}Z beta says hello on stderr)")));
  EXPECT_TRUE(contains(readText(run / "logs" / "sim_main.log"), "Z sim_main done after 40 ticks"));
  EXPECT_TRUE(fs::exists(run / "logs" / "toro_launch.log"));
  EXPECT_FALSE(fs::exists(run / "logs" / "can_only.log"));
  EXPECT_TRUE(fs::is_directory(run / "pids"));
  EXPECT_TRUE(fs::is_empty(run / "pids"));
  const std::string json = readText(run / "launch.json");
  EXPECT_TRUE(contains(json, "\"status\": \"ended\", \"exit_code\": 0")) << json;
  EXPECT_TRUE(contains(json, "\"TORO_DOMAIN_ID\": \"17\"")) << json;
  EXPECT_TRUE(contains(json, "{\"name\": \"can_only\", \"reason\": \"when: bridge == can is false\"}"))
      << json;
  EXPECT_TRUE(
      contains(json, "\"exit_code\": 0, \"signal\": null, \"core_dumped\": false, \"stop_requested\": true"))
      << json;
  const auto pids = recordedPids(run);
  EXPECT_EQ(pids.size(), 3u);
  for (const pid_t p : pids) EXPECT_FALSE(pidAlive(p)) << p;
}

TEST(Launcher, DefaultRunDirIsTimestampedWithVariablesUnderCwd) {
  TempDir tmp;
  Launcher l({"--profile", (kProfiles / "system.yaml").string(), "--bin-dir", kFake.parent_path().string(),
              "--ticks", "10", "--scenario", "scen/push recovery.yaml"},
             tmp.path());
  ASSERT_EQ(l.wait(), 0) << l.out() << l.err();
  ASSERT_TRUE(fs::is_directory(tmp.path() / "runs"));
  std::vector<std::string> runs;
  for (const auto& e : fs::directory_iterator(tmp.path() / "runs"))
    runs.push_back(e.path().filename().string());
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_TRUE(std::regex_match(runs[0], std::regex(R"(\d{8}T\d{6}Z_sim_push_recovery_lockstep)"))) << runs[0];
  EXPECT_TRUE(fs::exists(tmp.path() / "runs" / runs[0] / "logs" / "sim_main.log"));
  EXPECT_TRUE(contains(l.out(), "scenario=scen/push recovery.yaml")) << l.out();
}

TEST(Launcher, CrashStopsAllAndNamesProcessAndSignalWithLastLines) {
  TempDir tmp;
  const fs::path run = tmp.path() / "run";
  Launcher l(systemArgs(run, {"--ticks", "400", "--set", "beta_crash_at=4", "--set", "beta_burst=3000"}));
  EXPECT_EQ(l.wait(), 1) << l.out() << l.err();
  EXPECT_TRUE(contains(l.err(), "process 'beta' (pid ")) << l.err();
  EXPECT_TRUE(contains(l.err(), "died unexpectedly: signal SIGSEGV")) << l.err();
  EXPECT_TRUE(contains(l.out(), "[beta] burst line 2999\n[beta] last words of beta before segv\n"))
      << l.out();
  EXPECT_TRUE(contains(readText(run / "logs" / "beta.log"), "Z last words of beta before segv\n"));
  // The crash is reported only after the last lines were relayed.
  EXPECT_LT(l.out().find("last words of beta"), l.out().find("died unexpectedly"));
  EXPECT_TRUE(contains(l.out(), "[alpha] alpha stopping on SIGINT")) << l.out();
  EXPECT_TRUE(contains(readText(run / "launch.json"), "\"signal\": \"SIGSEGV\""))
      << readText(run / "launch.json");
  EXPECT_TRUE(contains(readText(run / "launch.json"), "\"status\": \"failed\", \"exit_code\": 1"));
  for (const pid_t p : recordedPids(run)) EXPECT_FALSE(pidAlive(p)) << p;
}

TEST(Launcher, NonZeroExitIsNamedWithExitCode) {
  TempDir tmp;
  Launcher l(betaCrashArgs(tmp.path() / "run", "400", {"--set", "beta_crash_how=exit:7"}));
  EXPECT_EQ(l.wait(), 1) << l.out() << l.err();
  EXPECT_TRUE(contains(l.err(), "process 'beta'")) << l.err();
  EXPECT_TRUE(contains(l.err(), "died unexpectedly: exit code 7")) << l.err();
}

TEST(Launcher, RestartOnFailureIsBounded) {
  TempDir tmp;
  const fs::path run = tmp.path() / "run";
  Launcher l(betaCrashArgs(run, "2000", {"--set", "beta_crash_how=abort", "--restart", "beta"}));
  EXPECT_EQ(l.wait(), 1) << l.out() << l.err();
  const std::string& out = l.out();
  EXPECT_TRUE(contains(out, "[beta] beta start 3 pid=")) << out;
  EXPECT_FALSE(contains(out, "beta start 4")) << out;
  expectMentions(out, {"beta died (signal SIGABRT", "restarting in 50 ms (restart 1/2)",
                       "restarting in 50 ms (restart 2/2)"});
  expectMentions(l.err(), {"process 'beta'", "signal SIGABRT", "after 2 restarts, the maximum"});
  const std::string json = readText(run / "launch.json");
  EXPECT_TRUE(contains(json, "\"restarts\": 2")) << json;
  // The main process never ran to the end: the run was stopped.
  EXPECT_FALSE(contains(out, "sim_main done")) << out;
  for (const pid_t p : recordedPids(run)) EXPECT_FALSE(pidAlive(p)) << p;
}

TEST(Launcher, RestartRecoversAndRunEndsCleanly) {
  TempDir tmp;
  const fs::path run = tmp.path() / "run";
  Launcher l(betaCrashArgs(run, "80", {"--set", "beta_crash_runs=1", "--restart", "beta"}));
  EXPECT_EQ(l.wait(), 0) << l.out() << l.err();
  EXPECT_TRUE(contains(l.out(), "[beta] beta start 2 pid=")) << l.out();
  EXPECT_FALSE(contains(l.out(), "beta start 3")) << l.out();
  EXPECT_TRUE(contains(l.out(), "[sim_main] sim_main done after 80 ticks")) << l.out();
  EXPECT_TRUE(contains(l.out(), "[beta] beta stopping on SIGINT")) << l.out();
  const std::string beta_log = readText(run / "logs" / "beta.log");
  EXPECT_TRUE(contains(beta_log, "beta start 1")) << beta_log;  // the log keeps both runs
  EXPECT_TRUE(contains(beta_log, "beta start 2")) << beta_log;
  EXPECT_TRUE(contains(readText(run / "launch.json"), "\"restarts\": 1"));
}

TEST(Launcher, WithoutRestartPolicyACrashIsFatalEvenIfRestartWouldHelp) {
  TempDir tmp;
  Launcher l(betaCrashArgs(tmp.path() / "run", "80", {"--set", "beta_crash_runs=1"}));
  EXPECT_EQ(l.wait(), 1) << l.out() << l.err();
  EXPECT_FALSE(contains(l.out(), "beta start 2")) << l.out();
}

TEST(Launcher, SigintStopsEveryChildAndExits130) {
  RunUntilSignalled r;
  ASSERT_TRUE(r.started());
  const pid_t alpha = readPid(r.run / "pids" / "alpha.pid");
  const pid_t beta = readPid(r.run / "pids" / "beta.pid");
  ASSERT_GT(alpha, 0);
  ASSERT_GT(beta, 0);
  EXPECT_EQ(readPid(r.run / "pids" / "toro_launch.pid"), r.launcher.pid());
  EXPECT_TRUE(pidAlive(alpha));
  EXPECT_TRUE(pidAlive(beta));
  ASSERT_EQ(::kill(r.launcher.pid(), SIGINT), 0);
  EXPECT_EQ(r.launcher.wait(), 130) << r.launcher.out() << r.launcher.err();
  EXPECT_FALSE(pidAlive(alpha));
  EXPECT_FALSE(pidAlive(beta));
  expectMentions(r.launcher.out(), {"stopping: received SIGINT", "[alpha] alpha stopping on SIGINT",
                                    "[beta] beta stopping on SIGINT"});
  EXPECT_TRUE(contains(readText(r.run / "launch.json"), "\"status\": \"interrupted\", \"exit_code\": 130"));
}

TEST(Launcher, SigtermAlsoStopsCleanly) {
  RunUntilSignalled r;
  ASSERT_TRUE(r.started());
  const pid_t beta = readPid(r.run / "pids" / "beta.pid");
  ASSERT_GT(beta, 0);
  ASSERT_EQ(::kill(r.launcher.pid(), SIGTERM), 0);
  EXPECT_EQ(r.launcher.wait(), 130) << r.launcher.out() << r.launcher.err();
  EXPECT_FALSE(pidAlive(beta));
  EXPECT_TRUE(contains(r.launcher.out(), "stopping: received SIGTERM")) << r.launcher.out();
}

TEST(Launcher, StubbornProcessIsKilledAfterTimeoutAndItsGroupWithIt) {
  TempDir tmp;
  const fs::path run = tmp.path() / "run";
  Launcher l(profileArgs(kProfiles / "stubborn.yaml", run));
  EXPECT_EQ(l.wait(), 1) << l.out() << l.err();
  const std::string& out = l.out();
  expectMentions(out,
                 {"[main] main done after 30 ticks", "stubborn still running 300 ms after SIGINT: SIGKILL",
                  "stubborn killed (signal SIGKILL)", "bad_stopper stopped with exit code 4"});
  EXPECT_TRUE(contains(l.err(), "not every process stopped cleanly")) << l.err();
  const pid_t grandchild = readPid(run / "stubborn.grandchild.pid");
  ASSERT_GT(grandchild, 0);
  EXPECT_FALSE(pidAlive(grandchild));
  for (const pid_t p : recordedPids(run)) EXPECT_FALSE(pidAlive(p)) << p;
  EXPECT_TRUE(contains(readText(run / "launch.json"), "\"killed_after_timeout\": true"));
}

TEST(Launcher, SecondSignalWhileStoppingKillsAtOnce) {
  TempDir tmp;
  const fs::path run = tmp.path() / "run";
  Launcher l(profileArgs(kProfiles / "escalate.yaml", run));
  // Both have installed their signal handlers once they have printed their first line.
  ASSERT_TRUE(waitForText(run / "logs" / "main.log", "main start 1"));
  ASSERT_TRUE(waitForText(run / "logs" / "stubborn.log", "stubborn start 1"));
  ASSERT_EQ(::kill(l.pid(), SIGINT), 0);
  // main stops at once; stubborn ignores SIGINT and has a 20 s stop timeout.
  ASSERT_TRUE(waitForText(run / "logs" / "toro_launch.log", "stopping stubborn"));
  ASSERT_EQ(::kill(l.pid(), SIGINT), 0);
  EXPECT_EQ(l.wait(), 130) << l.out() << l.err();
  EXPECT_TRUE(contains(l.out(), "again while stopping: killing every remaining process now")) << l.out();
  EXPECT_TRUE(contains(l.out(), "stubborn killed (signal SIGKILL)")) << l.out();
  EXPECT_FALSE(contains(l.out(), "still running 20000 ms after SIGINT")) << l.out();
  EXPECT_TRUE(contains(l.out(), "warning: stubborn was killed on a second signal")) << l.out();
  EXPECT_TRUE(contains(l.out(), "[main] main stopping on SIGINT")) << l.out();
}

TEST(Launcher, DryRunPrintsResolvedCommandsAndStartsNothing) {
  TempDir tmp;
  const fs::path bin = tmp.path() / "bin";
  fs::create_directories(bin);
  for (const char* n : {"drive_emulator", "state_estimator", "dcm_planner", "cam_optimizer", "wbc",
                        "sim_bridge", "hw_bridge"}) {
    fs::create_symlink(kFake, bin / n);
  }
  Launcher l({"--profile", kToroProfile.string(), "--bin-dir", bin.string(), "--dry-run", "--scenario",
              "kneel", "--ticks", "25"},
             tmp.path(), {"TORO_DOMAIN_ID=42"});
  ASSERT_EQ(l.wait(), 0) << l.out() << l.err();
  const std::string& out = l.out();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(# run dir: (\S+) \(not created\))"))) << out;
  const std::string run_dir = m[1];
  EXPECT_TRUE(std::regex_search(run_dir, std::regex(R"(/runs/\d{8}T\d{6}Z_sim_kneel_lockstep$)"))) << run_dir;
  EXPECT_TRUE(contains(out, "\nTORO_DOMAIN_ID=42\n")) << out;
  EXPECT_TRUE(contains(out, "\nTORO_RUN_DIR=" + run_dir + "\n")) << out;
  EXPECT_TRUE(contains(out, "\nFASTRTPS_DEFAULT_PROFILES_FILE=")) << out;
  EXPECT_TRUE(contains(out, "[sim_bridge] " + (bin / "sim_bridge").string() +
                                " --domain 42 --mode lockstep --run-dir " + run_dir +
                                " --scenario kneel --ticks 25 --set plant=bullet --set push=none"
                                " --set realtime_max_lag=3 --set lockstep_command_delay=1 --set start_com_dx=0 --set mass_scale=1"
                                " --set com_offset=0,0,0"
                                " --set friction=scenario --set sensor_noise=config\n"))
      << out;
  EXPECT_TRUE(contains(out, "[wbc] " + (bin / "wbc").string() + " --domain 42 --mode lockstep")) << out;
  EXPECT_TRUE(contains(out, "# skipped hw_bridge: when: bridge == can is false")) << out;
  EXPECT_FALSE(contains(out, "[hw_bridge]")) << out;
  EXPECT_FALSE(fs::exists(tmp.path() / "runs"));

  Launcher can(
      {"--profile", kToroProfile.string(), "--bin-dir", bin.string(), "--dry-run", "--bridge", "can"},
      tmp.path());
  ASSERT_EQ(can.wait(), 0) << can.out() << can.err();
  EXPECT_LT(can.out().find("[drive_emulator]"), can.out().find("[state_estimator]")) << can.out();
  EXPECT_LT(can.out().find("[wbc]"), can.out().find("[hw_bridge]")) << can.out();
  EXPECT_TRUE(contains(can.out(), "# skipped sim_bridge")) << can.out();
  EXPECT_TRUE(contains(can.out(), "TORO_DOMAIN_ID=0\n")) << can.out();

  // Executables missing from the bin dir: still printed, but the exit code says it would fail.
  Launcher missing({"--profile", kToroProfile.string(), "--bin-dir", tmp.path().string(), "--dry-run"},
                   tmp.path());
  EXPECT_EQ(missing.wait(), 2);
  EXPECT_TRUE(contains(missing.out(), "NOT FOUND: " + (tmp.path() / "wbc").string())) << missing.out();
  EXPECT_TRUE(contains(missing.err(), "process 'wbc': executable")) << missing.err();
}

TEST(Launcher, ToroProfileRunsEndToEndWithStandInServices) {
  TempDir tmp;
  const fs::path bin = tmp.path() / "bin";
  fs::create_directories(bin);
  for (const char* n : {"state_estimator", "dcm_planner", "cam_optimizer", "wbc", "sim_bridge"})
    fs::create_symlink(kFake, bin / n);
  const fs::path run = tmp.path() / "run";
  Launcher l({"--profile", kToroProfile.string(), "--bin-dir", bin.string(), "--run-dir", run.string(),
              "--ticks", "20"});
  ASSERT_EQ(l.wait(), 0) << l.out() << l.err();
  EXPECT_TRUE(contains(l.out(), "[sim_bridge] sim_bridge done after 20 ticks")) << l.out();
  for (const char* n : {"state_estimator", "dcm_planner", "cam_optimizer", "wbc"}) {
    EXPECT_TRUE(
        contains(readText(run / "logs" / (std::string(n) + ".log")), std::string(n) + " stopping on SIGINT"))
        << n;
  }
}

TEST(Launcher, BadInputExits2BeforeStartingAnything) {
  TempDir tmp;
  const fs::path run = tmp.path() / "run";
  {
    Launcher l(systemArgs(run, {"--bridge", "cam"}));
    EXPECT_EQ(l.wait(), 2);
    EXPECT_TRUE(contains(l.err(), "--bridge cam: value 'cam' of variable 'bridge' is not one of: sim, can"))
        << l.err();
  }
  {
    Launcher l(systemArgs(run, {"--ticks", "many"}));
    EXPECT_EQ(l.wait(), 2);
    EXPECT_TRUE(contains(l.err(), "--ticks many: value 'many' of variable 'ticks' is not an integer"))
        << l.err();
  }
  {
    Launcher l(systemArgs(run, {"--set", "nokey"}));
    EXPECT_EQ(l.wait(), 2);
    EXPECT_TRUE(contains(l.err(), "--set nokey: expected key=value")) << l.err();
  }
  {
    Launcher l(systemArgs(run, {"--restart", "gamma"}));
    EXPECT_EQ(l.wait(), 2);
    EXPECT_TRUE(contains(l.err(), "has no process 'gamma'")) << l.err();
  }
  {
    Launcher l(systemArgs(run, {"--no-such-flag"}));
    EXPECT_EQ(l.wait(), 2);
  }
  {
    Launcher l({"--run-dir", run.string()});  // --profile is required
    EXPECT_EQ(l.wait(), 2);
    EXPECT_TRUE(contains(l.err(), "--profile")) << l.err();
  }
  {
    const fs::path bad = tmp.path() / "bad.yaml";
    std::ofstream(bad)
        << "version: 1\nprocesses:\n  - name: a\n    exe: launch_fake_service\n    restart: always\n";
    Launcher l({"--profile", bad.string(), "--run-dir", run.string()});
    EXPECT_EQ(l.wait(), 2);
    EXPECT_TRUE(contains(l.err(), bad.string() + ":5:14: processes[0] (a).restart: invalid value 'always'"))
        << l.err();
  }
  {
    Launcher l({"--profile", (kProfiles / "system.yaml").string(), "--bin-dir", tmp.path().string(),
                "--run-dir", run.string()});
    EXPECT_EQ(l.wait(), 2);
    EXPECT_TRUE(contains(l.err(), "process 'alpha': executable")) << l.err();
  }
  {
    Launcher l(systemArgs(run), std::nullopt, {"TORO_DOMAIN_ID=nine"});
    EXPECT_EQ(l.wait(), 2);
    EXPECT_TRUE(contains(l.err(), "environment variable TORO_DOMAIN_ID")) << l.err();
  }
  EXPECT_FALSE(fs::exists(run)) << "a run folder was created for bad input";
}

TEST(LauncherScheduling, ProfileSchedulingIsAppliedAndRecordedInLaunchJson) {
  if (geteuid() != 0)
    GTEST_SKIP() << "needs root to give a process SCHED_FIFO (this test runs as uid " << geteuid() << ")";
  if (!fifoPermitted())
    GTEST_SKIP()
        << "running as root but the kernel refuses SCHED_FIFO here (container without CAP_SYS_NICE?)";
  TempDir tmp;
  const fs::path run = tmp.path() / "run";
  Launcher l(schedArgs(run, {"--set", "realtime_scheduling=on", "--ticks", "400"}));
  ASSERT_TRUE(waitForText(run / "logs" / "rt.log", "rt start 1")) << l.out();
  ASSERT_TRUE(waitForText(run / "logs" / "plain.log", "plain start 1")) << l.out();
  const pid_t rt = readPid(run / "pids" / "rt.pid");
  const pid_t plain = readPid(run / "pids" / "plain.pid");
  ASSERT_GT(rt, 0);
  ASSERT_GT(plain, 0);
  // What the kernel says about the running processes: what the profile asked for.
  EXPECT_EQ(sched_getscheduler(rt), SCHED_FIFO);
  EXPECT_EQ(procSchedPolicy(rt), SCHED_FIFO);
  sched_param param{};
  ASSERT_EQ(sched_getparam(rt, &param), 0);
  EXPECT_EQ(param.sched_priority, 10);
  EXPECT_EQ(affinityOf(rt), std::vector<int>{0});
  // No scheduling entry: inherited from the launcher, as without realtime_scheduling.
  EXPECT_EQ(sched_getscheduler(plain), sched_getscheduler(0));
  EXPECT_EQ(affinityOf(plain), affinityOf(0));
  ASSERT_EQ(l.wait(), 0) << l.out() << l.err();

  const std::string& out = l.out();
  EXPECT_TRUE(contains(out, "[rt] sched policy=fifo priority=10 cpus=0 TORO_MLOCKALL=1\n")) << out;
  EXPECT_TRUE(contains(out, "[plain] sched policy=other priority=0 cpus=" + cpusText(affinityOf(0)) +
                                " TORO_MLOCKALL=(unset)\n"))
      << out;
  EXPECT_TRUE(
      contains(out, "[toro_launch] rt: scheduling SCHED_FIFO priority 10 on CPUs 0, mlockall (as requested)"))
      << out;
  EXPECT_FALSE(contains(out, "warning")) << out;
  const std::string json = readText(run / "launch.json");
  EXPECT_TRUE(contains(json,
                       "\"scheduling_requested\": {\"policy\": \"fifo\", \"priority\": 10, \"cpus\": [0], "
                       "\"mlockall\": true}"))
      << json;
  EXPECT_TRUE(contains(json,
                       "\"scheduling_obtained\": {\"policy\": \"fifo\", \"priority\": 10, \"cpus\": [0], "
                       "\"as_requested\": true}"))
      << json;
  EXPECT_TRUE(contains(json, "\"scheduling_requested\": null")) << json;  // plain
  EXPECT_TRUE(contains(json, "\"scheduling_obtained\": {\"policy\": \"other\", \"priority\": 0, \"cpus\": [" +
                                 std::regex_replace(cpusText(affinityOf(0)), std::regex(","), ", ") +
                                 "], \"as_requested\": null}"))
      << json;
}

TEST(LauncherScheduling, RealtimeSchedulingOffLeavesEveryProcessAsBefore) {
  TempDir tmp;
  const fs::path run = tmp.path() / "run";
  Launcher l(schedArgs(run, {"--ticks", "20"}));
  ASSERT_EQ(l.wait(), 0) << l.out() << l.err();
  const std::string policy = sched_getscheduler(0) == SCHED_FIFO ? "fifo" : "other";
  EXPECT_TRUE(contains(l.out(), "[rt] sched policy=" + policy)) << l.out();
  EXPECT_TRUE(contains(l.out(), "cpus=" + cpusText(affinityOf(0)) + " TORO_MLOCKALL=(unset)\n")) << l.out();
  EXPECT_FALSE(contains(l.out(), "scheduling SCHED")) << l.out();
  const std::string json = readText(run / "launch.json");
  EXPECT_FALSE(contains(json, "\"scheduling_requested\": {")) << json;
  EXPECT_FALSE(contains(json, "\"as_requested\": true")) << json;
  EXPECT_FALSE(contains(json, "TORO_MLOCKALL")) << json;
}

TEST(LauncherScheduling, RefusedSchedulingIsAWarningAndTheRunGoesOn) {
  std::vector<std::string> prefix;
  TempDir tmp;
  if (geteuid() == 0) {
    // Root may do anything: run the launcher as nobody (no capabilities, RLIMIT_RTPRIO 0 below).
    if (!fs::exists("/usr/bin/setpriv"))
      GTEST_SKIP() << "running as root and no /usr/bin/setpriv to drop privileges";
    prefix = {"/usr/bin/setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", "--"};
    ASSERT_EQ(::chmod(tmp.path().c_str(), 0777), 0);
  } else if (fifoPermitted()) {
    GTEST_SKIP() << "this user may use SCHED_FIFO (RLIMIT_RTPRIO or CAP_SYS_NICE): no refusal to provoke";
  }
  rlimit saved{};
  ASSERT_EQ(getrlimit(RLIMIT_RTPRIO, &saved), 0);
  rlimit none = saved;
  none.rlim_cur = 0;
  ASSERT_EQ(setrlimit(RLIMIT_RTPRIO, &none), 0);
  const fs::path run = tmp.path() / "run";
  Launcher l(schedArgs(run, {"--set", "realtime_scheduling=on", "--ticks", "20"}), std::nullopt, {}, prefix);
  setrlimit(RLIMIT_RTPRIO, &saved);
  ASSERT_EQ(l.wait(), 0) << l.out() << l.err();
  const std::string& out = l.out();
  EXPECT_TRUE(contains(out,
                       "[rt] [toro_launch] warning: rt: cannot set SCHED_FIFO priority 10: Operation not "
                       "permitted (needs root, CAP_SYS_NICE or a high enough RLIMIT_RTPRIO); it runs with "
                       "the launcher's (normal) scheduling\n"))
      << out;
  // The affinity needs no privilege: still applied.
  EXPECT_TRUE(contains(out, "[rt] sched policy=other priority=0 cpus=0 TORO_MLOCKALL=1\n")) << out;
  EXPECT_TRUE(contains(out,
                       "[toro_launch] warning: rt runs with SCHED_OTHER on CPUs 0, not the requested "
                       "SCHED_FIFO priority 10 on CPUs 0, mlockall (the system refused; see its log); "
                       "going on"))
      << out;
  EXPECT_TRUE(
      contains(readText(run / "logs" / "rt.log"), "[toro_launch] warning: rt: cannot set SCHED_FIFO"));
  EXPECT_TRUE(contains(out, "[rt] rt done after 20 ticks")) << out;
  const std::string json = readText(run / "launch.json");
  EXPECT_TRUE(contains(json, "\"scheduling_requested\": {\"policy\": \"fifo\", \"priority\": 10")) << json;
  EXPECT_TRUE(contains(json,
                       "\"scheduling_obtained\": {\"policy\": \"other\", \"priority\": 0, \"cpus\": [0], "
                       "\"as_requested\": false}"))
      << json;
}

TEST(LauncherScheduling, CpuTheMachineDoesNotHaveIsBadInput) {
  TempDir tmp;
  const fs::path profile = tmp.path() / "p.yaml";
  std::ofstream(profile)
      << "version: 1\nvariables:\n  domain: 0\n  realtime_scheduling: {default: \"off\", "
         "choices: [\"on\", \"off\"]}\nprocesses:\n  - name: rt\n    exe: launch_fake_service\n"
         "    scheduling: {policy: fifo, priority: 10, cpus: [0, 1023]}\n";
  const fs::path run = tmp.path() / "run";
  Launcher l(profileArgs(profile, run, {"--set", "realtime_scheduling=on"}));
  EXPECT_EQ(l.wait(), 2);
  EXPECT_TRUE(contains(l.err(), profile.string() +
                                    ":8:56: processes[0] (rt).scheduling.cpus[1]: process 'rt' asks "
                                    "for CPU 1023, which this machine does not have"))
      << l.err();
  EXPECT_FALSE(fs::exists(run));
}
