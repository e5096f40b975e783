#include "toro_launch/supervisor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

extern char** environ;

namespace toro::launch {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Signals the launcher handles itself through the signalfd.
constexpr int kHandledSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGCHLD};
// A line longer than this is relayed in pieces rather than buffered without bound.
constexpr size_t kMaxLine = 16 * 1024;

std::string utcNow() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  tm t{};
  gmtime_r(&ts.tv_sec, &t);
  char buf[40];
  const size_t n = strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &t);
  snprintf(buf + n, sizeof buf - n, ".%03ldZ", ts.tv_nsec / 1000000);
  return buf;
}

std::string signalName(int sig) {
  if (const char* abbrev = sigabbrev_np(sig)) return std::string("SIG") + abbrev;
  return "signal " + std::to_string(sig);
}

void writeAll(int fd, const std::string& data) {
  size_t off = 0;
  while (off < data.size()) {
    const ssize_t n = ::write(fd, data.data() + off, data.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;  // stdout closed or full disk: keep supervising, the log is best effort
    }
    off += static_cast<size_t>(n);
  }
}

std::string jsonStr(const std::string& s) {
  std::string o = "\"";
  for (const unsigned char c : s) {
    switch (c) {
      case '"':
        o += "\\\"";
        break;
      case '\\':
        o += "\\\\";
        break;
      case '\n':
        o += "\\n";
        break;
      case '\r':
        o += "\\r";
        break;
      case '\t':
        o += "\\t";
        break;
      default:
        if (c < 0x20) {
          char b[8];
          snprintf(b, sizeof b, "\\u%04x", c);
          o += b;
        } else {
          o += static_cast<char>(c);
        }
    }
  }
  return o + "\"";
}

std::string jsonStrList(const std::vector<std::string>& v) {
  std::string o = "[";
  for (size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + jsonStr(v[i]);
  return o + "]";
}

std::string jsonMap(const std::vector<std::pair<std::string, std::string>>& m) {
  std::string o = "{";
  for (size_t i = 0; i < m.size(); ++i)
    o += (i ? ", " : "") + jsonStr(m[i].first) + ": " + jsonStr(m[i].second);
  return o + "}";
}

// The scheduling a process actually got, read back from its pid once it has exec'd.
struct ObtainedScheduling {
  std::string policy;  // fifo, other, rr, batch, idle, deadline
  int priority = 0;
  std::vector<int> cpus;
};

std::string policyName(int policy) {
  switch (policy) {
    case SCHED_FIFO:
      return "fifo";
    case SCHED_OTHER:
      return "other";
    case SCHED_RR:
      return "rr";
    case SCHED_BATCH:
      return "batch";
    case SCHED_IDLE:
      return "idle";
#ifdef SCHED_DEADLINE
    case SCHED_DEADLINE:
      return "deadline";
#endif
    default:
      return "policy " + std::to_string(policy);
  }
}

std::optional<ObtainedScheduling> readScheduling(pid_t pid) {
  ObtainedScheduling o;
  const int policy = sched_getscheduler(pid);
  sched_param param{};
  cpu_set_t set;
  CPU_ZERO(&set);
  if (policy < 0 || sched_getparam(pid, &param) != 0 || sched_getaffinity(pid, sizeof set, &set) != 0) {
    return std::nullopt;
  }
  o.policy = policyName(policy & ~SCHED_RESET_ON_FORK);
  o.priority = param.sched_priority;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &set)) o.cpus.push_back(cpu);
  return o;
}

// "0-3,6" for the CPU list {0,1,2,3,6}.
std::string cpuList(const std::vector<int>& cpus) {
  std::string o;
  for (size_t i = 0; i < cpus.size();) {
    size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    if (!o.empty()) o += ",";
    o += std::to_string(cpus[i]);
    if (j > i) o += "-" + std::to_string(cpus[j]);
    i = j + 1;
  }
  return o.empty() ? "none" : o;
}

std::string describeScheduling(const std::string& policy, int priority, const std::vector<int>& cpus) {
  std::string o = policy == "fifo" ? "SCHED_FIFO priority " + std::to_string(priority) : "SCHED_" + policy;
  if (policy != "fifo") {
    for (char& c : o) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  return o + " on CPUs " + (cpus.empty() ? std::string("(not pinned)") : cpuList(cpus));
}

bool schedulingMatches(const SchedulingSpec& want, const ObtainedScheduling& got) {
  if (got.policy != schedPolicyName(want.policy)) return false;
  if (want.policy == SchedPolicy::kFifo && got.priority != want.priority) return false;
  if (!want.cpus.empty()) {
    std::vector<int> sorted = want.cpus;
    std::sort(sorted.begin(), sorted.end());
    if (sorted != got.cpus) return false;
  }
  return true;
}

// Writes a launcher warning on the child's stderr (the pipe to its log). Runs in the forked child.
void childWarn(const char* fmt, const char* name, const char* what, int err, const char* consequence) {
  char buf[512];
  const int n = snprintf(buf, sizeof buf, fmt, name, what, strerror(err), consequence);
  if (n > 0) writeAll(STDERR_FILENO, std::string(buf, std::min(static_cast<size_t>(n), sizeof buf - 1)));
}

// Applies a scheduling entry to the calling (forked, not yet exec'd) process. Policy and affinity
// survive exec; mlockall does not and travels as TORO_MLOCKALL in the environment. A refusal is a
// warning in the process's log, and the process goes on with what it has.
void applySchedulingInChild(const SchedulingSpec& s, const char* name, const char* policy_text,
                            const char* cpus_text) {
  if (!s.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (const int cpu : s.cpus) CPU_SET(cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) {
      childWarn(
          "[toro_launch] warning: %s: cannot pin to CPUs %s: %s (CPU offline or outside this cgroup's "
          "cpuset?); %s\n",
          name, cpus_text, errno, "it runs on any CPU it is allowed");
    }
  }
  sched_param param{};
  param.sched_priority = s.policy == SchedPolicy::kFifo ? s.priority : 0;
  const int policy = s.policy == SchedPolicy::kFifo ? SCHED_FIFO : SCHED_OTHER;
  if (sched_setscheduler(0, policy, &param) != 0) {
    const int err = errno;
    childWarn(err == EPERM ? "[toro_launch] warning: %s: cannot set %s: %s (needs root, CAP_SYS_NICE or a "
                             "high enough RLIMIT_RTPRIO); %s\n"
                           : "[toro_launch] warning: %s: cannot set %s: %s; %s\n",
              name, policy_text, err, "it runs with the launcher's (normal) scheduling");
  }
}

struct RunRecord {
  pid_t pid = -1;
  std::optional<ObtainedScheduling> scheduling;  // read back after the exec
  std::string start;
  std::string stop;
  std::optional<int> exit_code;
  std::optional<int> signal;
  bool core_dumped = false;
  bool stop_requested = false;        // the launcher sent SIGINT
  bool killed_after_timeout = false;  // the launcher had to send SIGKILL
};

enum class State { kPending, kRunning, kRestartWait, kDone };

struct Child {
  const ResolvedProcess* spec = nullptr;
  State state = State::kPending;
  pid_t pid = -1;
  int fd = -1;
  std::string partial;
  FILE* log = nullptr;
  int restarts = 0;
  std::vector<RunRecord> runs;
  Clock::time_point restart_at{};
  Clock::time_point stop_deadline{};
  bool sigint_sent = false;
  bool sigkill_sent = false;
};

enum class EndReason { kNone, kMainExited, kAllEnded, kFailure, kSignal };

class Supervisor {
 public:
  Supervisor(const ResolvedLaunch& launch, std::vector<std::string> argv, int signal_fd)
      : launch_(launch), argv_(std::move(argv)), signal_fd_(signal_fd) {
    for (const auto& p : launch_.processes) {
      Child c;
      c.spec = &p;
      children_.push_back(std::move(c));
    }
  }

  ~Supervisor() {
    for (auto& c : children_) {
      if (c.fd >= 0) ::close(c.fd);
      if (c.log) fclose(c.log);
    }
    if (launcher_log_) fclose(launcher_log_);
  }

  int run() {
    if (const int rc = prepareRunDir(); rc != 0) return rc;
    start_utc_ = utcNow();
    // Grandchildren that outlive a service are re-parented to us, so we reap them too.
    prctl(PR_SET_CHILD_SUBREAPER, 1);
    note("run dir " + run_dir_.string());
    writeLaunchJson("running");
    next_start_at_ = Clock::now() + std::chrono::milliseconds(children_.front().spec->start_delay_ms);

    while (true) {
      const auto now = Clock::now();
      if (end_ == EndReason::kNone) {
        startDue(now);
        restartDue(now);
      }
      if (end_ == EndReason::kNone && allEnded()) {
        beginStop(EndReason::kAllEnded, "every process ended cleanly");
      }
      if (end_ != EndReason::kNone) {
        stopStep(Clock::now());
        if (noneRunning()) break;
      }
      waitForEvents();
    }
    return finish();
  }

 private:
  int prepareRunDir() {
    run_dir_ = launch_.run_dir;
    std::error_code ec;
    if (launch_.run_dir_is_default) {
      // Two launches in the same second with the same variables get distinct folders.
      for (int i = 2; fs::exists(run_dir_, ec); ++i)
        run_dir_ = launch_.run_dir.string() + "_" + std::to_string(i);
    }
    for (const fs::path& d : {run_dir_, run_dir_ / "logs", run_dir_ / "pids"}) {
      fs::create_directories(d, ec);
      if (ec || !fs::is_directory(d)) {
        const std::string msg =
            "cannot create run folder " + d.string() + ": " + (ec ? ec.message() : "not a directory");
        fprintf(stderr, "toro_launch: error: %s\n", msg.c_str());
        return kExitBadInput;
      }
    }
    launcher_log_ = fopen((run_dir_ / "logs" / "toro_launch.log").c_str(), "we");
    writePidFile("toro_launch", getpid());
    for (auto& c : children_) {
      c.log = fopen((run_dir_ / "logs" / (c.spec->name + ".log")).c_str(), "we");
      if (!c.log) {
        fprintf(stderr, "toro_launch: error: cannot create %s: %s\n",
                (run_dir_ / "logs" / (c.spec->name + ".log")).c_str(), strerror(errno));
        return kExitBadInput;
      }
    }
    return 0;
  }

  void writePidFile(const std::string& name, pid_t pid) {
    std::ofstream f(run_dir_ / "pids" / (name + ".pid"), std::ios::trunc);
    f << pid << "\n";
  }

  void removePidFile(const std::string& name) {
    std::error_code ec;
    fs::remove(run_dir_ / "pids" / (name + ".pid"), ec);
  }

  // A launcher message: stdout with the [toro_launch] prefix, logs/toro_launch.log, and, when it is
  // about one process, that process's log too so its log tells its whole story.
  void note(const std::string& msg, Child* about = nullptr) {
    const std::string ts = utcNow();
    writeAll(STDOUT_FILENO, "[toro_launch] " + msg + "\n");
    if (launcher_log_) {
      fprintf(launcher_log_, "%s %s\n", ts.c_str(), msg.c_str());
      fflush(launcher_log_);
    }
    if (about && about->log) {
      fprintf(about->log, "%s [toro_launch] %s\n", ts.c_str(), msg.c_str());
      fflush(about->log);
    }
  }

  void error(const std::string& msg, Child* about = nullptr) {
    note("ERROR: " + msg, about);
    writeAll(STDERR_FILENO, "toro_launch: error: " + msg + "\n");
  }

  // ---- output relay ----

  void emitLines(Child& c, bool flush_partial) {
    std::string out;
    std::string log;
    const std::string ts = utcNow();
    size_t begin = 0;
    while (true) {
      const size_t nl = c.partial.find('\n', begin);
      size_t end = nl;
      if (nl == std::string::npos) {
        const size_t rest = c.partial.size() - begin;
        if (rest == 0 || (!flush_partial && rest < kMaxLine)) break;
        end = c.partial.size();
      }
      std::string line = c.partial.substr(begin, end - begin);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      out += "[" + c.spec->name + "] " + line + "\n";
      log += ts + " " + line + "\n";
      begin = nl == std::string::npos ? end : nl + 1;
    }
    c.partial.erase(0, begin);
    if (!out.empty()) {
      writeAll(STDOUT_FILENO, out);
      if (c.log) {
        fputs(log.c_str(), c.log);
        fflush(c.log);
      }
    }
  }

  // Reads what is available; on EOF (or with `final`, everything left) flushes and closes the pipe.
  void readPipe(Child& c, bool final) {
    if (c.fd < 0) return;
    char buf[8192];
    while (true) {
      const ssize_t n = ::read(c.fd, buf, sizeof buf);
      if (n > 0) {
        c.partial.append(buf, static_cast<size_t>(n));
        emitLines(c, false);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      const bool eof = n == 0;
      if (eof || final || (errno != EAGAIN && errno != EWOULDBLOCK)) {
        emitLines(c, true);
        ::close(c.fd);
        c.fd = -1;
      }
      return;
    }
  }

  // ---- starting ----

  void startDue(Clock::time_point now) {
    while (next_start_ < children_.size() && now >= next_start_at_ && end_ == EndReason::kNone) {
      Child& c = children_[next_start_];
      spawn(c);
      ++next_start_;
      if (next_start_ < children_.size()) {
        next_start_at_ =
            Clock::now() + std::chrono::milliseconds(children_[next_start_].spec->start_delay_ms);
      }
    }
  }

  void restartDue(Clock::time_point now) {
    for (auto& c : children_) {
      if (c.state == State::kRestartWait && now >= c.restart_at && end_ == EndReason::kNone) spawn(c);
    }
  }

  std::vector<std::string> childEnv(const Child& c) const {
    // Per-process values replace common ones of the same name.
    std::vector<std::pair<std::string, std::string>> overrides = launch_.env;
    for (const auto& kv : c.spec->env) {
      const auto same = std::find_if(overrides.begin(), overrides.end(),
                                     [&](const auto& o) { return o.first == kv.first; });
      if (same != overrides.end()) {
        same->second = kv.second;
      } else {
        overrides.push_back(kv);
      }
    }
    std::vector<std::string> env;
    for (char** e = environ; *e; ++e) {
      const std::string entry = *e;
      const std::string key = entry.substr(0, entry.find('='));
      const bool overridden =
          std::any_of(overrides.begin(), overrides.end(), [&](const auto& kv) { return kv.first == key; });
      if (!overridden) env.push_back(entry);
    }
    for (const auto& [k, v] : overrides) env.push_back(k + "=" + v);
    return env;
  }

  void spawn(Child& c) {
    const ResolvedProcess& p = *c.spec;
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) {
      failToStart(c, std::string("pipe: ") + strerror(errno));
      return;
    }
    // The child reports a failed exec through this pipe; a successful exec closes it (O_CLOEXEC).
    int exec_err[2];
    if (pipe2(exec_err, O_CLOEXEC) != 0) {
      const int err = errno;
      ::close(fds[0]);
      ::close(fds[1]);
      failToStart(c, std::string("pipe: ") + strerror(err));
      return;
    }

    // Everything the child needs is prepared before fork(); the launcher is single-threaded, so the
    // child may still format its scheduling warnings with snprintf.
    std::vector<std::string> env = childEnv(c);
    std::vector<char*> envp;
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    std::vector<std::string> args = p.argv;
    std::vector<char*> argvp;
    for (auto& a : args) argvp.push_back(a.data());
    argvp.push_back(nullptr);
    std::string policy_text;
    std::string cpus_text;
    if (p.scheduling) {
      policy_text = p.scheduling->policy == SchedPolicy::kFifo
                        ? "SCHED_FIFO priority " + std::to_string(p.scheduling->priority)
                        : "SCHED_OTHER";
      cpus_text = cpuList(p.scheduling->cpus);
    }

    const pid_t pid = fork();
    if (pid == 0) {
      // Own process group: a terminal's Ctrl-C reaches only the launcher, and the launcher can signal
      // a service together with anything it started.
      setpgid(0, 0);
      for (const int s : kHandledSignals) ::signal(s, SIG_DFL);
      ::signal(SIGPIPE, SIG_DFL);
      sigset_t empty;
      sigemptyset(&empty);
      sigprocmask(SIG_SETMASK, &empty, nullptr);
      const int null_fd = ::open("/dev/null", O_RDONLY);
      if (null_fd >= 0 && null_fd != STDIN_FILENO) {
        dup2(null_fd, STDIN_FILENO);
        ::close(null_fd);
      }
      // One pipe for stdout and stderr keeps the two streams in the order the child wrote them.
      dup2(fds[1], STDOUT_FILENO);
      dup2(fds[1], STDERR_FILENO);
      if (p.scheduling)
        applySchedulingInChild(*p.scheduling, p.name.c_str(), policy_text.c_str(), cpus_text.c_str());
      execve(p.exe.c_str(), argvp.data(), envp.data());
      const int err = errno;
      (void)!::write(exec_err[1], &err, sizeof err);
      _exit(127);
    }
    const int fork_errno = errno;
    ::close(fds[1]);
    ::close(exec_err[1]);
    if (pid < 0) {
      ::close(fds[0]);
      ::close(exec_err[0]);
      failToStart(c, std::string("fork: ") + strerror(fork_errno));
      return;
    }
    // Also from here, so the group exists whichever side runs first (EACCES after the exec is fine).
    setpgid(pid, pid);
    int exec_errno = 0;
    ssize_t n;
    do {
      n = ::read(exec_err[0], &exec_errno, sizeof exec_errno);
    } while (n < 0 && errno == EINTR);
    ::close(exec_err[0]);
    if (n == static_cast<ssize_t>(sizeof exec_errno)) {
      ::close(fds[0]);
      ::waitpid(pid, nullptr, 0);
      failToStart(c, std::string("cannot start ") + p.exe.string() + ": " + strerror(exec_errno));
      return;
    }
    fcntl(fds[0], F_SETFL, fcntl(fds[0], F_GETFL) | O_NONBLOCK);
    c.pid = pid;
    c.fd = fds[0];
    c.partial.clear();
    c.state = State::kRunning;
    c.sigint_sent = false;
    c.sigkill_sent = false;
    RunRecord r;
    r.pid = pid;
    r.start = utcNow();
    // The exec has happened, so whatever the child set for itself is in place.
    r.scheduling = readScheduling(pid);
    c.runs.push_back(r);
    writePidFile(p.name, pid);
    note("started " + p.name + " (pid " + std::to_string(pid) + ")" +
             (c.restarts ? " restart " + std::to_string(c.restarts) + "/" + std::to_string(p.max_restarts)
                         : ""),
         &c);
    if (p.scheduling) reportScheduling(c);
  }

  void reportScheduling(Child& c) {
    const SchedulingSpec& want = *c.spec->scheduling;
    const auto& got = c.runs.back().scheduling;
    const std::string wanted = describeScheduling(schedPolicyName(want.policy), want.priority, want.cpus) +
                               (want.mlockall ? ", mlockall" : "");
    if (!got) {
      note("warning: " + c.spec->name + ": cannot read back its scheduling (asked for " + wanted + ")", &c);
    } else if (schedulingMatches(want, *got)) {
      note(c.spec->name + ": scheduling " + wanted + " (as requested)", &c);
    } else {
      note("warning: " + c.spec->name + " runs with " +
               describeScheduling(got->policy, got->priority, got->cpus) + ", not the requested " + wanted +
               " (the system refused; see its log); going on",
           &c);
    }
  }

  void failToStart(Child& c, const std::string& why) {
    c.state = State::kDone;
    failure_ = "process '" + c.spec->name + "' could not be started: " + why;
    error(failure_, &c);
    beginStop(EndReason::kFailure, failure_);
  }

  // ---- events ----

  void waitForEvents() {
    std::vector<pollfd> pfds;
    std::vector<Child*> owners;
    pfds.push_back({signal_fd_, POLLIN, 0});
    owners.push_back(nullptr);
    for (auto& c : children_) {
      if (c.fd >= 0) {
        pfds.push_back({c.fd, POLLIN, 0});
        owners.push_back(&c);
      }
    }
    const int timeout = nextTimeoutMs();
    const int n = ::poll(pfds.data(), pfds.size(), timeout);
    if (n <= 0) return;  // timer expiry or EINTR: the loop re-evaluates its timers
    // Pipes before signals, so a child's last lines are relayed before its exit is reported.
    for (size_t i = 1; i < pfds.size(); ++i) {
      if (pfds[i].revents) readPipe(*owners[i], false);
    }
    if (pfds[0].revents & POLLIN) readSignals();
  }

  int nextTimeoutMs() const {
    std::optional<Clock::time_point> next;
    auto consider = [&](Clock::time_point t) {
      if (!next || t < *next) next = t;
    };
    if (end_ == EndReason::kNone) {
      if (next_start_ < children_.size()) consider(next_start_at_);
      for (const auto& c : children_)
        if (c.state == State::kRestartWait) consider(c.restart_at);
    } else {
      for (const auto& c : children_)
        if (c.state == State::kRunning && c.sigint_sent && !c.sigkill_sent) consider(c.stop_deadline);
    }
    if (!next) return -1;
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(*next - Clock::now()).count();
    return static_cast<int>(std::clamp<long long>(left, 0, 60000));
  }

  void readSignals() {
    signalfd_siginfo info{};
    while (::read(signal_fd_, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
      const int sig = static_cast<int>(info.ssi_signo);
      if (sig == SIGCHLD) {
        reap();
        continue;
      }
      ++signals_received_;
      if (end_ == EndReason::kNone) {
        beginStop(EndReason::kSignal, "received " + signalName(sig));
      } else if (signals_received_ == 1) {
        note("received " + signalName(sig) + " while already stopping; send another to kill everything now");
      } else if (!escalated_) {
        escalated_ = true;
        note("received " + signalName(sig) + " again while stopping: killing every remaining process now");
        for (auto& c : children_) {
          if (c.state == State::kRunning && !c.sigkill_sent) sendKill(c);
        }
      }
    }
    // SIGCHLDs coalesce; reap anyway in case one was merged with another signal's wake-up.
    reap();
  }

  void reap() {
    int status = 0;
    pid_t pid;
    while ((pid = ::waitpid(-1, &status, WNOHANG)) > 0) {
      for (auto& c : children_) {
        if (c.state == State::kRunning && c.pid == pid) {
          onExit(c, status);
          break;
        }
      }
    }
  }

  void sendKill(Child& c) {
    c.sigkill_sent = true;
    c.runs.back().killed_after_timeout = true;
    ::kill(-c.pid, SIGKILL);
  }

  void onExit(Child& c, int status) {
    // Everything the process wrote before dying is already in the pipe: relay it before reporting.
    readPipe(c, true);
    // Anything the service left behind in its group goes with it.
    ::kill(-c.pid, SIGKILL);
    removePidFile(c.spec->name);
    RunRecord& r = c.runs.back();
    r.stop = utcNow();
    if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) {
      r.signal = WTERMSIG(status);
      r.core_dumped = WCOREDUMP(status);
    }
    const std::string how = describeWaitStatus(status);
    const std::string& name = c.spec->name;
    const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    c.pid = -1;
    c.state = State::kDone;

    if (end_ != EndReason::kNone) {
      if (c.sigkill_sent) {
        unclean_.push_back(name + (escalated_
                                       ? std::string(" was killed on a second signal")
                                       : " did not stop within " + std::to_string(c.spec->stop_timeout_ms) +
                                             " ms and was killed"));
        note(name + " killed (" + how + ")", &c);
      } else if (!clean) {
        unclean_.push_back(name + " stopped with " + how);
        note(name + " stopped with " + how, &c);
      } else {
        note(name + " stopped (" + how + ")", &c);
      }
      return;
    }
    if (clean) {
      note(name + " exited cleanly (" + how + ")", &c);
      if (c.spec->role == Role::kMain)
        beginStop(EndReason::kMainExited, "main process " + name + " exited cleanly");
      return;
    }
    if (c.spec->restart == RestartPolicy::kOnFailure && c.restarts < c.spec->max_restarts) {
      ++c.restarts;
      c.state = State::kRestartWait;
      c.restart_at = Clock::now() + std::chrono::milliseconds(c.spec->restart_delay_ms);
      note(name + " died (" + how + "); restarting in " + std::to_string(c.spec->restart_delay_ms) +
               " ms (restart " + std::to_string(c.restarts) + "/" + std::to_string(c.spec->max_restarts) +
               ")",
           &c);
      return;
    }
    failure_ = "process '" + name + "' (pid " + std::to_string(r.pid) + ") died unexpectedly: " + how;
    if (c.spec->restart == RestartPolicy::kOnFailure) {
      failure_ += " (after " + std::to_string(c.restarts) + " restart" + (c.restarts == 1 ? "" : "s") +
                  ", the maximum)";
    }
    error(failure_, &c);
    beginStop(EndReason::kFailure, failure_);
  }

  // ---- stopping ----

  void beginStop(EndReason reason, const std::string& why) {
    if (end_ != EndReason::kNone) return;
    end_ = reason;
    end_message_ = why;
    note("stopping: " + why);
    for (auto& c : children_) {
      if (c.state == State::kRestartWait) {
        c.state = State::kDone;
        note(c.spec->name + ": restart cancelled", &c);
      }
    }
  }

  // Stops processes one at a time in reverse start order: SIGINT to the group, SIGKILL after the
  // process's stop_timeout_ms.
  void stopStep(Clock::time_point now) {
    for (auto it = children_.rbegin(); it != children_.rend(); ++it) {
      Child& c = *it;
      if (c.state != State::kRunning) continue;
      if (!c.sigint_sent) {
        c.sigint_sent = true;
        c.runs.back().stop_requested = true;
        c.stop_deadline = now + std::chrono::milliseconds(c.spec->stop_timeout_ms);
        note("stopping " + c.spec->name + " (SIGINT to process group " + std::to_string(c.pid) + ")", &c);
        ::kill(-c.pid, SIGINT);
      } else if (!c.sigkill_sent && now >= c.stop_deadline) {
        note(c.spec->name + " still running " + std::to_string(c.spec->stop_timeout_ms) +
                 " ms after SIGINT: SIGKILL",
             &c);
        sendKill(c);
      }
      return;  // the next process is stopped once this one is gone
    }
  }

  bool noneRunning() const {
    return std::none_of(children_.begin(), children_.end(),
                        [](const Child& c) { return c.state == State::kRunning; });
  }

  bool allEnded() const {
    return next_start_ == children_.size() &&
           std::all_of(children_.begin(), children_.end(),
                       [](const Child& c) { return c.state == State::kDone; });
  }

  int finish() {
    // Reap anything left (e.g. grandchildren handed to us as subreaper) so no zombie remains.
    for (auto& c : children_)
      if (c.fd >= 0) readPipe(c, true);
    // Groups were SIGKILLed as their leaders were reaped (on_exit); a bounded wait (1 s) for the last
    // SIGKILLed grandchildren, woken by SIGCHLD, not by polling.
    const auto give_up = Clock::now() + std::chrono::seconds(1);
    while (true) {
      int status = 0;
      const pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid > 0) continue;
      if (pid < 0 || Clock::now() >= give_up) break;  // ECHILD: nothing left to reap
      pollfd p{signal_fd_, POLLIN, 0};
      ::poll(&p, 1, 100);
      signalfd_siginfo info{};
      while (::read(signal_fd_, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
      }
    }
    int code = kExitClean;
    std::string status_text = "ended";
    std::string message = end_message_;
    switch (end_) {
      case EndReason::kFailure:
        code = kExitFailed;
        status_text = "failed";
        message = failure_;
        break;
      case EndReason::kSignal:
        code = kExitInterrupted;
        status_text = "interrupted";
        break;
      default:
        if (!unclean_.empty()) {
          code = kExitFailed;
          status_text = "failed";
          message = "run ended (" + end_message_ + ") but not every process stopped cleanly";
        }
    }
    for (const auto& u : unclean_) note("warning: " + u);
    if (code == kExitFailed && end_ != EndReason::kFailure) error(message);
    stop_utc_ = utcNow();
    writeLaunchJson(status_text, code, message);
    note("done: " + status_text + " (exit code " + std::to_string(code) + "); record " +
         (run_dir_ / "launch.json").string());
    removePidFile("toro_launch");
    return code;
  }

  static std::string jsonCpus(const std::vector<int>& cpus) {
    std::string o = "[";
    for (size_t i = 0; i < cpus.size(); ++i) o += (i ? ", " : "") + std::to_string(cpus[i]);
    return o + "]";
  }

  // What the profile asked for (null: no scheduling entry, or realtime_scheduling=off).
  static std::string jsonRequested(const ResolvedProcess& p) {
    if (!p.scheduling) return "null";
    const SchedulingSpec& s = *p.scheduling;
    return std::string("{\"policy\": \"") + schedPolicyName(s.policy) +
           "\", \"priority\": " + std::to_string(s.priority) +
           ", \"cpus\": " + (s.cpus.empty() ? "null" : jsonCpus(s.cpus)) +
           ", \"mlockall\": " + (s.mlockall ? "true" : "false") + "}";
  }

  // What the process got (always read back; as_requested is null when nothing was requested).
  static std::string jsonObtained(const ResolvedProcess& p, const RunRecord& r) {
    if (!r.scheduling) return "null";
    const ObtainedScheduling& g = *r.scheduling;
    return "{\"policy\": " + jsonStr(g.policy) + ", \"priority\": " + std::to_string(g.priority) +
           ", \"cpus\": " + jsonCpus(g.cpus) + ", \"as_requested\": " +
           (p.scheduling ? (schedulingMatches(*p.scheduling, g) ? "true" : "false") : "null") + "}";
  }

  void writeLaunchJson(const std::string& status, std::optional<int> code = std::nullopt,
                       const std::string& message = "") {
    std::ostringstream o;
    o << "{\n  \"launcher\": {\"argv\": " << jsonStrList(argv_) << ", \"pid\": " << getpid()
      << ", \"profile\": " << jsonStr(launch_.profile_file.string())
      << ", \"bin_dir\": " << jsonStr(launch_.bin_dir.string()) << ",\n    \"start\": " << jsonStr(start_utc_)
      << ", \"stop\": " << (stop_utc_.empty() ? "null" : jsonStr(stop_utc_))
      << ", \"status\": " << jsonStr(status) << ", \"exit_code\": " << (code ? std::to_string(*code) : "null")
      << ", \"message\": " << jsonStr(message) << ", \"unclean_stops\": " << jsonStrList(unclean_) << "},\n";
    o << "  \"run_dir\": " << jsonStr(run_dir_.string()) << ",\n";
    o << "  \"variables\": " << jsonMap(launch_.variables) << ",\n";
    o << "  \"env\": " << jsonMap(launch_.env) << ",\n";
    o << "  \"processes\": [";
    for (size_t i = 0; i < children_.size(); ++i) {
      const Child& c = children_[i];
      const ResolvedProcess& p = *c.spec;
      o << (i ? "," : "") << "\n    {\"name\": " << jsonStr(p.name)
        << ", \"role\": " << jsonStr(p.role == Role::kMain ? "main" : "service")
        << ", \"exe\": " << jsonStr(p.exe.string()) << ",\n     \"argv\": " << jsonStrList(p.argv)
        << ",\n     \"env\": " << jsonMap(p.env)
        << ", \"restart\": " << jsonStr(p.restart == RestartPolicy::kOnFailure ? "on-failure" : "never")
        << ", \"max_restarts\": " << p.max_restarts << ", \"restart_delay_ms\": " << p.restart_delay_ms
        << ", \"start_delay_ms\": " << p.start_delay_ms << ", \"stop_timeout_ms\": " << p.stop_timeout_ms
        << ", \"restarts\": " << c.restarts << ",\n     \"scheduling_requested\": " << jsonRequested(p)
        << ",\n     \"runs\": [";
      for (size_t j = 0; j < c.runs.size(); ++j) {
        const RunRecord& r = c.runs[j];
        o << (j ? ", " : "") << "{\"pid\": " << r.pid << ", \"start\": " << jsonStr(r.start)
          << ", \"stop\": " << (r.stop.empty() ? "null" : jsonStr(r.stop))
          << ", \"exit_code\": " << (r.exit_code ? std::to_string(*r.exit_code) : "null")
          << ", \"signal\": " << (r.signal ? jsonStr(signalName(*r.signal)) : "null")
          << ", \"core_dumped\": " << (r.core_dumped ? "true" : "false")
          << ", \"stop_requested\": " << (r.stop_requested ? "true" : "false")
          << ", \"killed_after_timeout\": " << (r.killed_after_timeout ? "true" : "false")
          << ", \"scheduling_obtained\": " << jsonObtained(p, r) << "}";
      }
      o << "]}";
    }
    o << "\n  ],\n  \"skipped\": [";
    for (size_t i = 0; i < launch_.skipped.size(); ++i) {
      o << (i ? ", " : "") << "{\"name\": " << jsonStr(launch_.skipped[i].name)
        << ", \"reason\": " << jsonStr(launch_.skipped[i].reason) << "}";
    }
    o << "]\n}\n";
    // Write-then-rename so a reader never sees half a record.
    const fs::path tmp = run_dir_ / "launch.json.tmp";
    {
      std::ofstream f(tmp, std::ios::trunc);
      f << o.str();
    }
    std::error_code ec;
    fs::rename(tmp, run_dir_ / "launch.json", ec);
  }

  const ResolvedLaunch& launch_;
  std::vector<std::string> argv_;
  int signal_fd_;
  std::vector<Child> children_;
  fs::path run_dir_;
  FILE* launcher_log_ = nullptr;
  size_t next_start_ = 0;
  Clock::time_point next_start_at_{};
  EndReason end_ = EndReason::kNone;
  std::string end_message_;
  std::string failure_;
  std::vector<std::string> unclean_;
  bool escalated_ = false;
  int signals_received_ = 0;  // SIGINT/SIGTERM/SIGHUP so far
  std::string start_utc_;
  std::string stop_utc_;
};

}  // namespace

int blockLauncherSignals() {
  sigset_t set;
  sigemptyset(&set);
  for (const int s : kHandledSignals) sigaddset(&set, s);
  if (sigprocmask(SIG_BLOCK, &set, nullptr) != 0) return -1;
  signal(SIGPIPE, SIG_IGN);
  return signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
}

std::string describeWaitStatus(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return "signal " + signalName(WTERMSIG(status)) + (WCOREDUMP(status) ? " (core dumped)" : "");
  }
  return "status " + std::to_string(status);
}

int runLaunch(const ResolvedLaunch& launch, const std::vector<std::string>& launcher_argv, int signal_fd) {
  Supervisor s(launch, launcher_argv, signal_fd);
  return s.run();
}

}  // namespace toro::launch
