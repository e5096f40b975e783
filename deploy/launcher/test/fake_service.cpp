// launch_fake_service: a test fixture standing in for a toro-standup service or bridge in the
// launcher tests. It honours the services' common flags (--domain, --mode, --run-dir, --scenario,
// --config, --ticks) and misbehaves on request (crash, ignore SIGINT, leave a grandchild behind).
// It is not a service: it only prints lines.
#include <sched.h>
#include <signal.h>
#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>

namespace {

volatile sig_atomic_t g_stop_signal = 0;

void onSignal(int sig) {
  g_stop_signal = sig;
}

struct Options {
  std::string name;
  std::string domain = "0";
  std::string mode = "lockstep";
  std::string run_dir = ".";
  std::string scenario = "stand";
  std::string config;
  long ticks = 0;  // 0 = until signalled
  long period_ms = 5;
  long crash_at_tick = 0;  // 0 = never
  std::string crash_how = "segv";
  long crash_runs = -1;  // crash only in the first N runs of this name in this run dir; -1 = always
  long burst = 0;        // lines printed right before crashing
  bool ignore_sigint = false;
  long exit_code_on_stop = 0;
  bool spawn_grandchild = false;
};

[[noreturn]] void usageError(const std::string& msg) {
  std::fprintf(stderr, "launch_fake_service: %s\n", msg.c_str());
  std::exit(2);
}

long toLong(const std::string& flag, const char* v) {
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(v, &end, 10);
  if (errno || end == v || *end) usageError(flag + ": '" + v + "' is not an integer");
  return n;
}

// The flags, by the kind of value they take.
struct TextFlag {
  const char* flag;
  std::string Options::*field;
};
struct NumberFlag {
  const char* flag;
  long Options::*field;
};
struct SwitchFlag {
  const char* flag;
  bool Options::*field;
};
const TextFlag kTextFlags[] = {{"--domain", &Options::domain},      {"--mode", &Options::mode},
                               {"--run-dir", &Options::run_dir},    {"--scenario", &Options::scenario},
                               {"--config", &Options::config},      {"--name", &Options::name},
                               {"--crash-how", &Options::crash_how}};
const NumberFlag kNumberFlags[] = {{"--ticks", &Options::ticks},
                                   {"--period-ms", &Options::period_ms},
                                   {"--crash-at-tick", &Options::crash_at_tick},
                                   {"--crash-runs", &Options::crash_runs},
                                   {"--burst", &Options::burst},
                                   {"--exit-code-on-stop", &Options::exit_code_on_stop}};
const SwitchFlag kSwitchFlags[] = {{"--ignore-sigint", &Options::ignore_sigint},
                                   {"--spawn-grandchild", &Options::spawn_grandchild}};

// Sets the field of flag `f` from its value (read by `value`); false when `f` is no flag of the table.
template <class Value>
bool setFlag(Options& o, const std::string& f, const Value& value) {
  for (const auto& t : kTextFlags) {
    if (f == t.flag) {
      o.*t.field = value();
      return true;
    }
  }
  for (const auto& n : kNumberFlags) {
    if (f == n.flag) {
      o.*n.field = toLong(f, value());
      return true;
    }
  }
  for (const auto& b : kSwitchFlags) {
    if (f == b.flag) {
      o.*b.field = true;
      return true;
    }
  }
  return false;
}

Options parse(int argc, char** argv) {
  Options o;
  const char* slash = std::strrchr(argv[0], '/');
  o.name = slash ? slash + 1 : argv[0];
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usageError(f + " needs a value");
      return argv[++i];
    };
    if (f == "--set")
      (void)
          value();  // process-specific key=value settings: the real services take them, the fake ignores them
    else if (!setFlag(o, f, value))
      usageError("unknown flag " + f);
  }
  if (o.mode != "lockstep" && o.mode != "realtime") usageError("--mode must be lockstep|realtime");
  return o;
}

// Counts this process's starts in <run-dir>/<name>.starts; returns the 1-based start number.
long countStart(const Options& o) {
  const std::string path = o.run_dir + "/" + o.name + ".starts";
  long n = 0;
  {
    std::ifstream in(path);
    in >> n;
  }
  std::ofstream(path, std::ios::trunc) << n + 1 << "\n";
  return n + 1;
}

[[noreturn]] void crash(const Options& o) {
  // One write() for the burst and the last words, then death at once: the launcher gets the data
  // and the SIGCHLD together and must still relay every line before reporting the crash.
  std::string text;
  for (long i = 0; i < o.burst; ++i) text += "burst line " + std::to_string(i) + "\n";
  text += "last words of " + o.name + " before " + o.crash_how + "\n";
  std::fflush(stdout);
  for (size_t off = 0; off < text.size();) {
    const ssize_t n = ::write(STDOUT_FILENO, text.data() + off, text.size() - off);
    if (n <= 0) break;
    off += static_cast<size_t>(n);
  }
  if (o.crash_how == "abort") std::abort();
  if (o.crash_how.rfind("exit:", 0) == 0) std::_Exit(std::atoi(o.crash_how.c_str() + 5));
  ::signal(SIGSEGV, SIG_DFL);
  ::raise(SIGSEGV);
  std::_Exit(99);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const Options o = parse(argc, argv);
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  if (o.ignore_sigint) {
    ::signal(SIGINT, SIG_IGN);
  } else {
    sigaction(SIGINT, &sa, nullptr);
  }

  const char* env_domain = std::getenv("TORO_DOMAIN_ID");
  const char* env_run_dir = std::getenv("TORO_RUN_DIR");
  const char* env_qos = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  const char* env_extra = std::getenv("FAKE_EXTRA");
  const long start = countStart(o);
  std::printf("%s start %ld pid=%d domain=%s mode=%s scenario=%s config=%s ticks=%ld\n", o.name.c_str(),
              start, static_cast<int>(getpid()), o.domain.c_str(), o.mode.c_str(), o.scenario.c_str(),
              o.config.c_str(), o.ticks);
  std::printf("env TORO_DOMAIN_ID=%s TORO_RUN_DIR=%s FASTRTPS_DEFAULT_PROFILES_FILE=%s FAKE_EXTRA=%s\n",
              env_domain ? env_domain : "(unset)", env_run_dir ? env_run_dir : "(unset)",
              env_qos ? env_qos : "(unset)", env_extra ? env_extra : "(unset)");
  std::fprintf(stderr, "%s says hello on stderr\n", o.name.c_str());
  {
    // The scheduling the launcher gave us, seen from inside, and the mlockall request it passed on.
    const int policy = sched_getscheduler(0);
    sched_param param{};
    sched_getparam(0, &param);
    cpu_set_t set;
    CPU_ZERO(&set);
    sched_getaffinity(0, sizeof set, &set);
    std::string cpus;
    for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
      if (!CPU_ISSET(cpu, &set)) continue;
      if (!cpus.empty()) cpus += ',';
      cpus += std::to_string(cpu);
    }
    const char* mlock = std::getenv("TORO_MLOCKALL");
    std::printf("sched policy=%s priority=%d cpus=%s TORO_MLOCKALL=%s\n",
                policy == SCHED_FIFO    ? "fifo"
                : policy == SCHED_OTHER ? "other"
                                        : "?",
                param.sched_priority, cpus.c_str(), mlock ? mlock : "(unset)");
  }

  if (o.spawn_grandchild) {
    const pid_t child = fork();
    if (child == 0) {
      ::signal(SIGINT, SIG_IGN);
      ::signal(SIGTERM, SIG_IGN);
      for (;;) pause();
    }
    std::ofstream(o.run_dir + "/" + o.name + ".grandchild.pid", std::ios::trunc) << child << "\n";
    std::printf("grandchild pid=%d\n", static_cast<int>(child));
  }

  const bool crash_this_run = o.crash_at_tick > 0 && (o.crash_runs < 0 || start <= o.crash_runs);
  for (long tick = 1; o.ticks == 0 || tick <= o.ticks; ++tick) {
    if (g_stop_signal) break;
    if (crash_this_run && tick == o.crash_at_tick) crash(o);
    if (tick % 10 == 0) std::printf("tick %ld\n", tick);
    timespec ts{o.period_ms / 1000, (o.period_ms % 1000) * 1000000L};
    nanosleep(&ts, nullptr);  // a signal cuts the sleep short; the loop then sees g_stop_signal
  }
  if (g_stop_signal) {
    std::printf("%s stopping on %s\n", o.name.c_str(), g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
    return static_cast<int>(o.exit_code_on_stop);
  }
  std::printf("%s done after %ld ticks\n", o.name.c_str(), o.ticks);
  return 0;
}
