// hw_bridge_bench (not in ctest): the bridge's CAN cycle against a drive_emulator process on the
// user-space buses, paced at the plan rate like the node (CLOCK_MONOTONIC, TIMER_ABSTIME).
//
// One measured cycle = what hw_bridge does on CAN every tick: master poll (drain TPDOs / heartbeats
// / sensor PDOs, supervision), the RobotState fields in robot order (joints, IMU, F/T), command
// encode + send (27 RPDOs, one SYNC per bus, one CanBus::sendBatch per bus). DDS publishing is not part of
// it.
//
// Reported: cycle time p50 / p99 / max in wall time and in thread CPU time (the wall time includes
// being preempted, e.g. by the emulator's hub threads that each send wakes on a 2-core machine), poll
// and command separately, wake-up lateness, frames per
// tick per bus (sent + received), bus load per bus: the planner's worst-case figure and the one
// measured from the frames that crossed the bench's endpoints (same bit-time model), overruns.
//
//   hw_bridge_bench [--ticks N] [--warmup N] [--config FILE] [--emulator PATH] [--shipped-timing]
//
// Bounded run time: connecting waits at most 30 s for the emulator's hubs, the SDO configuration is
// bounded by the plan's timeout and retries, the enable phase by 5 s, then N ticks (default 5000 =
// 5 s at 1 kHz). The emulator (placeholder plant, its output in <tmp>/drive_emulator.log) is killed
// on every exit path (and by the kernel if the bench dies: PR_SET_PDEATHSIG), so the bench can never
// leave a process behind that holds a pipe open.
//
// The default timing copies the integration tests' supervision times (PDO 1 s, heartbeat 2 s, enable
// 3 s, SDO 1 s): on a loaded machine the shipped 5 ms PDO timeout trips, and a faulted master sends
// the safe state instead of the command path being measured. `--shipped-timing` keeps the plan's.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "toro/core/time.hpp"
#include "toro/hw_bridge/bus_setup.hpp"
#include "toro_canopen/bus_planner.hpp"
#include "toro_canopen/master.hpp"

namespace {

using Clock = std::chrono::steady_clock;

// Forwards to a real bus and adds up the bus time of every frame that crosses it (sent or received),
// with the planner's bit-time model. A few additions per frame: part of the measured cycle.
class MeteredBus final : public toro::can::CanBus {
 public:
  MeteredBus(std::unique_ptr<toro::can::CanBus> inner, std::uint32_t nominal, std::uint32_t data)
      : CanBus(inner->name()), inner_(std::move(inner)), nominal_(nominal), data_(data) {}
  toro::can::CanStatus send(const canfd_frame& f, toro::can::FrameFormat fmt) noexcept override {
    const auto s = inner_->send(f, fmt);
    if (s == toro::can::CanStatus::kOk) {
      ++counters_.txFrames;
      bus_time_ += toro::can::frameDuration(toro::can::frameBits(f, fmt), nominal_, data_);
    }
    return s;
  }
  std::size_t sendBatch(const toro::can::TxFrame* frames, std::size_t n,
                        toro::can::CanStatus* status) noexcept override {
    const std::size_t ok = inner_->sendBatch(frames, n, status);
    for (std::size_t i = 0; i < n; ++i) {
      if (status[i] != toro::can::CanStatus::kOk) continue;
      ++counters_.txFrames;
      bus_time_ +=
          toro::can::frameDuration(toro::can::frameBits(frames[i].frame, frames[i].format), nominal_, data_);
    }
    return ok;
  }
  toro::can::CanStatus receive(toro::can::RxFrame& out, std::chrono::nanoseconds timeout) noexcept override {
    const auto s = inner_->receive(out, timeout);
    if (s == toro::can::CanStatus::kOk && !out.isError()) {
      ++counters_.rxFrames;
      bus_time_ += toro::can::frameDuration(toro::can::frameBits(out.frame, out.format), nominal_, data_);
    }
    return s;
  }
  toro::can::BusState state() const noexcept override { return inner_->state(); }
  void acknowledgeRestart() noexcept override { inner_->acknowledgeRestart(); }
  std::chrono::nanoseconds busTime() const noexcept { return bus_time_; }

 private:
  std::unique_ptr<toro::can::CanBus> inner_;
  std::uint32_t nominal_, data_;
  std::chrono::nanoseconds bus_time_{0};
};

// The drive emulator child: killed and reaped on every exit path.
class Emulator {
 public:
  Emulator(const std::string& exe, const std::vector<std::string>& args, const std::string& log) {
    std::vector<char*> argv;
    std::vector<std::string> all{exe};
    all.insert(all.end(), args.begin(), args.end());
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
      if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
      }
      ::execv(exe.c_str(), argv.data());
      ::_exit(127);
    }
  }
  ~Emulator() { stop(); }
  bool alive() {
    if (pid_ <= 0) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    return true;
  }
  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 100; ++i) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ::kill(pid_, SIGKILL);
    int st = 0;
    ::waitpid(pid_, &st, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

struct Stats {
  double p50, p99, max;
};
Stats stats(std::vector<std::int64_t> v) {
  if (v.empty()) return {0, 0, 0};
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return static_cast<double>(v[static_cast<std::size_t>(q * (v.size() - 1))]) * 1e-3;
  };
  return {at(0.50), at(0.99), static_cast<double>(v.back()) * 1e-3};
}

struct Options {
  long ticks = 5000;
  long warmup = 500;
  std::string config;
  std::string emulator = std::string(TORO_HW_BENCH_BIN_DIR) + "/drive_emulator";
  bool shippedTiming = false;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + ": missing value");
      return argv[++i];
    };
    if (a == "--ticks")
      o.ticks = std::stol(value());
    else if (a == "--warmup")
      o.warmup = std::stol(value());
    else if (a == "--config")
      o.config = value();
    else if (a == "--emulator")
      o.emulator = value();
    else if (a == "--shipped-timing")
      o.shippedTiming = true;
    else
      throw std::invalid_argument(
          "unknown option " + a +
          " (--ticks N, --warmup N, --config FILE, --emulator PATH, --shipped-timing)");
  }
  if (o.ticks < 100 || o.ticks > 600000) throw std::invalid_argument("--ticks must be in [100, 600000]");
  if (o.warmup < 0 || o.warmup > 60000) throw std::invalid_argument("--warmup must be in [0, 60000]");
  return o;
}

std::string readTextFile(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "r");
  std::string s;
  if (f) {
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
    std::fclose(f);
  }
  return s;
}

// Connects (bounded: 30 s) to the emulator's hubs, one metered bus per plan bus (`metered`: the same,
// for the counters).
std::vector<std::unique_ptr<toro::can::CanBus>> connectBuses(const toro::canopen::BusPlan& plan,
                                                             Emulator& emu, const std::string& emulator_log,
                                                             std::vector<MeteredBus*>& metered) {
  const auto t_connect = Clock::now();
  std::vector<std::unique_ptr<toro::can::CanBus>> buses;
  for (std::size_t b = 0; b < plan.buses.size(); ++b) {
    for (;;) {
      try {
        auto inner = toro::can::makeBus(toro::canopen::makeBusConfig(plan, b));
        auto m = std::make_unique<MeteredBus>(std::move(inner), plan.buses[b].nominalBitrate,
                                              plan.buses[b].dataBitrate);
        metered.push_back(m.get());
        buses.push_back(std::move(m));
        break;
      } catch (const std::exception& e) {
        if (!emu.alive())
          throw std::runtime_error("drive_emulator exited during start-up:\n" + readTextFile(emulator_log));
        if (Clock::now() - t_connect > std::chrono::seconds(30))
          throw std::runtime_error(std::string("no hub within 30 s: ") + e.what());
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
  }
  return buses;
}

// What the measured ticks recorded, and the counters at the start of the measurement.
struct Measurement {
  std::vector<std::int64_t> cycle, cycle_cpu, poll_ns, command_ns, late_ns;
  std::vector<std::uint64_t> tx0, rx0;
  std::vector<std::chrono::nanoseconds> bus0;
  std::uint64_t overruns = 0, not_ok = 0;
  std::int64_t measure_start = 0;
  double sensor_sink = 0;
};

[[noreturn]] void throwNotRunning(const toro::canopen::CanopenMaster& master,
                                  const toro::canopen::BusPlan& plan) {
  char why[128];
  toro::canopen::describeFaults(master.activeFaults(), why, sizeof why);
  const auto& f = master.firstFault();
  throw std::runtime_error(
      std::string("master not running before the measurement: ") + toro::canopen::toString(master.state()) +
      ", faults " + why + " (bus " + (f.bus >= 0 ? plan.buses[static_cast<std::size_t>(f.bus)].name : "-") +
      ", joint " + (f.joint >= 0 ? master.jointNames()[static_cast<std::size_t>(f.joint)] : "-") +
      ", sensor " + (f.sensor >= 0 ? master.sensorName(static_cast<std::size_t>(f.sensor)) : "-") + ")");
}

// The paced ticks: up to 5 s to enable plus o.warmup running ticks unmeasured, then o.ticks measured.
Measurement measure(toro::canopen::CanopenMaster& master, const toro::canopen::BusPlan& plan,
                    const std::vector<MeteredBus*>& metered, const Options& o) {
  const auto map = toro::hw_bridge::makeJointMap(master.jointNames());
  std::vector<double> tau(master.jointCount(), 0.0);
  std::array<double, toro::kNumJoints * 3> robot{};
  const std::int64_t period = static_cast<std::int64_t>(1e9 / plan.rateHz);
  const std::size_t n = static_cast<std::size_t>(o.ticks);
  const std::size_t nb = plan.buses.size();
  Measurement m;
  for (auto* v : {&m.cycle, &m.cycle_cpu, &m.poll_ns, &m.command_ns, &m.late_ns}) v->resize(n);
  m.tx0.resize(nb);
  m.rx0.resize(nb);
  m.bus0.resize(nb);

  std::int64_t next = toro::monotonicNs();
  long warm = 0;
  bool measuring = false;
  std::size_t k = 0;
  const std::int64_t enable_deadline = next + 5'000'000'000;
  while (k < n) {
    next += period;
    // As hw_bridge: missed ticks are skipped.
    if (const std::int64_t late = toro::monotonicNs() - next; late > period) {
      next += (late / period) * period;
      if (measuring) ++m.overruns;
    }
    const timespec ts{static_cast<time_t>(next / 1'000'000'000), static_cast<long>(next % 1'000'000'000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    const std::int64_t c0 = toro::threadCpuNs();  // the cycle's cost without the time it was preempted
    const std::int64_t t0 = toro::monotonicNs();
    const auto now = Clock::now();
    master.poll(now);
    const std::int64_t t1 = toro::monotonicNs();
    const auto& fb = master.feedback();
    for (std::size_t r = 0; r < toro::kNumJoints; ++r) {
      const auto p = static_cast<std::size_t>(map.plan_of_robot[r]);
      robot[r] = fb.position[p];
      robot[toro::kNumJoints + r] = fb.velocity[p];
      robot[2 * toro::kNumJoints + r] = fb.torque[p];
    }
    for (std::size_t i = 0; i < master.sensorCount(); ++i) {
      m.sensor_sink += master.sensorType(i) == toro::canopen::SensorType::kImu ? master.imu(i).quaternion[0]
                                                                               : master.ft(i).force[2];
    }
    for (std::size_t p = 0; p < tau.size(); ++p)
      tau[p] = -0.5 * robot[toro::kNumJoints + map.robot_of_plan[p]];
    const std::int64_t t2 = toro::monotonicNs();
    const auto status = master.command(tau, now);
    const std::int64_t t3 = toro::monotonicNs();
    const std::int64_t c3 = toro::threadCpuNs();
    if (!measuring) {
      if (master.state() == toro::canopen::MasterState::kRunning && ++warm >= o.warmup) {
        measuring = true;
        m.measure_start = toro::monotonicNs();
        for (std::size_t b = 0; b < nb; ++b) {
          m.tx0[b] = metered[b]->counters().txFrames;
          m.rx0[b] = metered[b]->counters().rxFrames;
          m.bus0[b] = metered[b]->busTime();
        }
      } else if (master.state() == toro::canopen::MasterState::kFault || t0 > enable_deadline) {
        throwNotRunning(master, plan);
      }
      continue;
    }
    m.cycle[k] = t3 - t0;
    m.cycle_cpu[k] = c3 - c0;
    m.poll_ns[k] = t1 - t0;
    m.command_ns[k] = t3 - t2;
    m.late_ns[k] = t0 - next;
    if (status != toro::canopen::CommandStatus::kOk) ++m.not_ok;
    ++k;
  }
  return m;
}

void printReport(const Options& o, const toro::canopen::BusPlan& plan,
                 const std::vector<MeteredBus*>& metered, const Measurement& m, double elapsed_s,
                 const char* final_state, const char* faults) {
  const std::size_t n = m.cycle.size();
  const double ticks_run = static_cast<double>(n);  // executed cycles (each sends one SYNC per bus)
  const Stats c = stats(m.cycle), cc = stats(m.cycle_cpu), pl = stats(m.poll_ns), cm = stats(m.command_ns),
              lt = stats(m.late_ns);
  const auto planned = toro::canopen::computeBusLoad(plan);
  std::printf("hw_bridge_bench: %zu measured ticks at %.0f Hz (%.2f s), %s timing (PDO timeout %u ms)\n", n,
              plan.rateHz, elapsed_s, o.shippedTiming ? "shipped" : "CI-load", plan.pdoTimeoutMs);
  std::printf("bridge cycle (poll + decode + command encode + send) [us]: p50 %.1f  p99 %.1f  max %.1f\n",
              c.p50, c.p99, c.max);
  std::printf("  the same in thread CPU time [us]: p50 %.1f  p99 %.1f  max %.1f\n", cc.p50, cc.p99, cc.max);
  std::printf("  poll [us]: p50 %.1f  p99 %.1f  max %.1f;  command [us]: p50 %.1f  p99 %.1f  max %.1f\n",
              pl.p50, pl.p99, pl.max, cm.p50, cm.p99, cm.max);
  std::printf("  wake-up lateness [us]: p50 %.1f  p99 %.1f  max %.1f;  overruns (ticks skipped) %llu\n",
              lt.p50, lt.p99, lt.max, static_cast<unsigned long long>(m.overruns));
  std::printf("master %s at the end (faults: %s), ticks whose command was not sent as torque: %llu\n",
              final_state, faults, static_cast<unsigned long long>(m.not_ok));
  std::printf("%-10s %9s %9s %9s %10s %12s %12s\n", "bus", "tx/tick", "rx/tick", "frames", "planned",
              "planned load", "measured load");
  double total = 0;
  for (std::size_t b = 0; b < plan.buses.size(); ++b) {
    const double tx = static_cast<double>(metered[b]->counters().txFrames - m.tx0[b]) / ticks_run;
    const double rx = static_cast<double>(metered[b]->counters().rxFrames - m.rx0[b]) / ticks_run;
    const double busy = std::chrono::duration<double>(metered[b]->busTime() - m.bus0[b]).count();
    total += tx + rx;
    std::printf("%-10s %9.2f %9.2f %9.2f %10zu %11.1f%% %12.1f%%\n", plan.buses[b].name.c_str(), tx, rx,
                tx + rx, planned[b].framesPerCycle, planned[b].load * 100, busy / elapsed_s * 100);
  }
  std::printf("all buses: %.2f frames per tick\n", total);
  std::fprintf(stderr, "(sensor checksum %g)\n", m.sensor_sink);
}

int run(const Options& o) {
  const std::string run_dir =
      std::filesystem::temp_directory_path() / ("hw_bridge_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(run_dir);
  struct Cleanup {
    std::string dir;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } cleanup{run_dir};

  auto plan = toro::hw_bridge::loadPlanForRun(o.config, run_dir);
  if (!o.shippedTiming) {
    plan.pdoTimeoutMs = 1000;
    plan.heartbeatTimeoutMs = 2000;
    plan.driveConsumerTimeoutMs = 2000;
    plan.enableTimeoutMs = 3000;
    plan.sdoTimeoutMs = 1000;
  }
  const int domain = 200 + static_cast<int>(::getpid() % 30);
  std::vector<std::string> args{"--mode", "realtime",          "--run-dir", run_dir,
                                "--set",  "plant=placeholder", "--domain",  std::to_string(domain)};
  if (!o.config.empty()) args.insert(args.end(), {"--config", o.config});
  Emulator emu(o.emulator, args, run_dir + "/drive_emulator.log");

  const auto t_connect = Clock::now();
  std::vector<MeteredBus*> metered;
  auto buses = connectBuses(plan, emu, run_dir + "/drive_emulator.log", metered);
  toro::canopen::CanopenMaster master(plan, std::move(buses));
  const auto t_configure = Clock::now();
  master.configure();  // bounded: (sdo_retries + 1) x sdo_timeout_ms per transfer; throws naming the node
  const auto t_start = Clock::now();
  master.start(t_start);
  std::fprintf(stderr, "hw_bridge_bench: hubs after %.0f ms, SDO configuration %.0f ms\n",
               std::chrono::duration<double, std::milli>(t_configure - t_connect).count(),
               std::chrono::duration<double, std::milli>(t_start - t_configure).count());

  const Measurement m = measure(master, plan, metered, o);
  const double elapsed_s = static_cast<double>(toro::monotonicNs() - m.measure_start) * 1e-9;
  const bool running = master.state() == toro::canopen::MasterState::kRunning;
  const char* final_state = toro::canopen::toString(master.state());
  char faults[128];
  toro::canopen::describeFaults(master.activeFaults(), faults, sizeof faults);
  master.shutdown();
  emu.stop();
  printReport(o, plan, metered, m, elapsed_s, final_state, faults);
  return running ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hw_bridge_bench: %s\n", e.what());
    return 1;
  }
}
