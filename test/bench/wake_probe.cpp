// wake_probe: can this machine hold the production supervision (a 3-tick watchdog, 10 ms deadlines)?
// A 1 kHz loop (clock_nanosleep to absolute deadlines) at SCHED_FIFO, pinned to one CPU, above every
// thread of the stack (which runs at FIFO 80), prints each wake-up later than the threshold with its
// CLOCK_REALTIME and CLOCK_MONOTONIC stamps (to set beside the processes' logs; after a stall the missed
// periods are skipped, so a stall is one line) and a summary at the end. Run one per CPU at the same time
// (their stamps show which stalls hit every CPU at once), beside a realtime run or on the idle machine
// (test/bench/PROFILE.md: this 2-core VM, idle, has 3-4 wake-ups over 5 ms and about 1 over 10 ms per minute
// on each CPU, up to 15 ms, so no scheduling of the stack's own can hold the 3-tick watchdog).
//
//   wake_probe --cpu N [--seconds 60] [--priority 95] [--threshold-us 1000]
//
// Exit codes: 0 done; 2 bad arguments (the message names the flag and the value; --cpu must be one of
// the CPUs this process may run on); 3 the scheduling was refused (SCHED_FIFO needs root or
// CAP_SYS_NICE; the message says which call).
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

namespace {

struct Args {
  long cpu = -1, seconds = 60, priority = 95, threshold_us = 1000;
};

// `text` as a whole decimal integer in [lo, hi], else an error naming `flag`.
bool parse(const char* flag, const char* text, long lo, long hi, long& out) {
  char* end = nullptr;
  errno = 0;
  const long v = text ? std::strtol(text, &end, 10) : 0;
  if (!text) {
    std::fprintf(stderr, "wake_probe: %s needs a value\n", flag);
    return false;
  }
  if (*text == '\0' || *end != '\0' || errno != 0 || v < lo || v > hi) {
    std::fprintf(stderr, "wake_probe: %s '%s': expected an integer in [%ld, %ld]\n", flag, text ? text : "",
                 lo, hi);
    return false;
  }
  out = v;
  return true;
}

std::int64_t ns(const timespec& t) {
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  // The CPUs this process may run on (its affinity mask: a cpuset or taskset may leave gaps), which is
  // what --cpu is checked against, not a count of online CPUs.
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) {
    std::fprintf(stderr, "wake_probe: sched_getaffinity failed: %s\n", std::strerror(errno));
    return 3;
  }
  char allowed_list[256] = "";
  for (int c = 0, used = 0; c < CPU_SETSIZE && used < static_cast<int>(sizeof allowed_list) - 8; ++c) {
    if (CPU_ISSET(c, &allowed))
      used += std::snprintf(allowed_list + used, sizeof allowed_list - used, used ? ",%d" : "%d", c);
  }
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    bool ok = false;
    if (f == "--cpu")
      ok = parse("--cpu", v, 0, CPU_SETSIZE - 1, a.cpu);
    else if (f == "--seconds")
      ok = parse("--seconds", v, 1, 86400, a.seconds);
    else if (f == "--priority")
      ok = parse("--priority", v, 1, 99, a.priority);
    else if (f == "--threshold-us")
      ok = parse("--threshold-us", v, 1, 1'000'000, a.threshold_us);
    else
      std::fprintf(stderr,
                   "wake_probe: unknown argument '%s' (--cpu, --seconds, --priority, --threshold-us)\n",
                   f.c_str());
    if (!ok) return 2;
    ++i;
  }
  if (a.cpu < 0) {
    std::fprintf(stderr, "wake_probe: --cpu N is required (this process may run on CPUs %s)\n", allowed_list);
    return 2;
  }
  if (!CPU_ISSET(static_cast<int>(a.cpu), &allowed)) {
    std::fprintf(stderr, "wake_probe: --cpu %ld: not a CPU this process may run on (%s)\n", a.cpu,
                 allowed_list);
    return 2;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<int>(a.cpu), &set);
  const sched_param p{.sched_priority = static_cast<int>(a.priority)};
  const char* refused = sched_setaffinity(0, sizeof set, &set) != 0  ? "sched_setaffinity"
                        : sched_setscheduler(0, SCHED_FIFO, &p) != 0 ? "sched_setscheduler(SCHED_FIFO)"
                        : mlockall(MCL_CURRENT | MCL_FUTURE) != 0    ? "mlockall"
                                                                     : nullptr;
  if (refused) {
    std::fprintf(stderr, "wake_probe: %s refused: %s (needs root or CAP_SYS_NICE/CAP_IPC_LOCK)\n", refused,
                 std::strerror(errno));
    return 3;
  }
  const std::int64_t period = 1'000'000, threshold = a.threshold_us * 1000;
  long over_threshold = 0, over_5ms = 0, over_10ms = 0;
  std::int64_t worst = 0;
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (long k = 0; k < a.seconds * 1000; ++k) {
    next.tv_nsec += period;
    if (next.tv_nsec >= 1'000'000'000) {
      next.tv_nsec -= 1'000'000'000;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const std::int64_t late = ns(now) - ns(next);
    // After a stall the missed periods are skipped, not caught up one after another: one stall, one line.
    if (late > period) next = now;
    worst = late > worst ? late : worst;
    over_5ms += late > 5'000'000;
    over_10ms += late > 10'000'000;
    if (late <= threshold) continue;
    ++over_threshold;
    timespec wall{};
    clock_gettime(CLOCK_REALTIME, &wall);
    tm utc{};
    gmtime_r(&wall.tv_sec, &utc);
    // CLOCK_MONOTONIC too: the bridges log their cycle clock's start on it (realtime_acceptance.py
    // places each stall on the run's ticks with it).
    std::printf("cpu %ld %04d-%02d-%02dT%02d:%02d:%02d.%03ldZ mono %.6f late %lld us\n", a.cpu,
                utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                wall.tv_nsec / 1'000'000, static_cast<double>(ns(now)) * 1e-9,
                static_cast<long long>(late / 1000));
    std::fflush(stdout);
  }
  std::printf(
      "cpu %ld: %ld s at FIFO %ld: %ld wake-ups over %ld us, %ld over 5 ms, %ld over 10 ms, max %lld us\n",
      a.cpu, a.seconds, a.priority, over_threshold, a.threshold_us, over_5ms, over_10ms,
      static_cast<long long>(worst / 1000));
  return 0;
}
