// hw_bridge_bench (not in ctest): the bridge's CAN cycle against the drive emulator process on the
// user-space buses. Per iteration, paced at the plan rate like the node: master poll, the RobotState
// fields in robot order (joints, IMU, F/T), command encode + SYNC. Reported: the CPU time of that
// cycle, frames per tick (sent + received, all buses) and the planner's bus load per bus.
//
//   hw_bridge_bench [--benchmark_...]      (starts <bin>/drive_emulator --set plant=placeholder itself)
#include <benchmark/benchmark.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "toro/hw_bridge/bus_setup.hpp"
#include "toro_canopen/bus_planner.hpp"
#include "toro_canopen/master.hpp"

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;

void BM_BridgeCycle(benchmark::State& state) {
  const std::string run_dir =
      std::filesystem::temp_directory_path() / ("hw_bridge_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(run_dir);
  const auto plan = toro::hw_bridge::loadPlanForRun("", run_dir);
  const std::string exe = std::filesystem::path(TORO_HW_BENCH_BIN_DIR) / "drive_emulator";
  std::vector<std::string> args{
      exe, "--mode", "realtime", "--run-dir", run_dir, "--set", "plant=placeholder", "--domain", "231"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t emu = -1;
  if (posix_spawn(&emu, exe.c_str(), nullptr, nullptr, argv.data(), environ) != 0) {
    state.SkipWithError(("cannot start " + exe).c_str());
    return;
  }
  std::vector<std::unique_ptr<toro::can::CanBus>> buses;
  for (std::size_t b = 0; b < plan.buses.size(); ++b) {
    for (int tries = 0;; ++tries) {
      try {
        buses.push_back(toro::can::makeBus(toro::canopen::makeBusConfig(plan, b)));
        break;
      } catch (const std::exception& e) {
        if (tries > 600) {
          state.SkipWithError(e.what());
          ::kill(emu, SIGTERM);
          return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
  }
  std::vector<toro::can::CanBus*> raw;
  for (auto& b : buses) raw.push_back(b.get());
  toro::canopen::CanopenMaster master(plan, std::move(buses));
  master.configure();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  master.start(Clock::now());
  const auto map = toro::hw_bridge::makeJointMap(master.jointNames());
  std::vector<double> tau(master.jointCount(), 0.0);
  std::array<double, toro::kNumJoints * 3> robot{};
  double imu_sink = 0;
  auto counted = [&] {
    std::uint64_t n = 0;
    for (auto* b : raw) n += b->counters().txFrames + b->counters().rxFrames;
    return n;
  };
  const std::uint64_t frames0 = counted();
  const std::int64_t period = static_cast<std::int64_t>(1e9 / plan.rateHz);
  timespec next;
  clock_gettime(CLOCK_MONOTONIC, &next);
  std::uint64_t ticks = 0;
  for (auto _ : state) {
    state.PauseTiming();
    next.tv_nsec += period;
    while (next.tv_nsec >= 1'000'000'000) next.tv_nsec -= 1'000'000'000, ++next.tv_sec;
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    state.ResumeTiming();
    const auto now = Clock::now();
    master.poll(now);
    const auto& fb = master.feedback();
    for (std::size_t r = 0; r < toro::kNumJoints; ++r) {
      const auto p = static_cast<std::size_t>(map.plan_of_robot[r]);
      robot[r] = fb.position[p];
      robot[toro::kNumJoints + r] = fb.velocity[p];
      robot[2 * toro::kNumJoints + r] = fb.torque[p];
    }
    for (std::size_t i = 0; i < master.sensorCount(); ++i) {
      imu_sink += master.sensorType(i) == toro::canopen::SensorType::Imu ? master.imu(i).quaternion[0]
                                                                         : master.ft(i).force[2];
    }
    benchmark::DoNotOptimize(robot);
    benchmark::DoNotOptimize(imu_sink);
    for (std::size_t p = 0; p < tau.size(); ++p) tau[p] = -0.5 * fb.velocity[p];
    benchmark::DoNotOptimize(master.command(tau, now));
    ++ticks;
  }
  state.counters["frames_per_tick"] = static_cast<double>(counted() - frames0) / static_cast<double>(ticks);
  state.counters["master_running"] = master.state() == toro::canopen::MasterState::Running ? 1 : 0;
  const auto loads = toro::canopen::computeBusLoad(plan);
  for (const auto& l : loads) state.counters["load_pct_" + l.bus] = l.load * 100;
  master.shutdown();
  ::kill(emu, SIGTERM);
  int status = 0;
  ::waitpid(emu, &status, 0);
  std::filesystem::remove_all(run_dir);
}
BENCHMARK(BM_BridgeCycle)->Iterations(5000)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
