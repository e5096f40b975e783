// canopen_bench: frames per tick and bus load of the default plan at 1 kHz, and the master's cycle
// cost (encode 27 RPDOs + decode 27 TPDOs). Not part of ctest.
//   canopen_bench [--benchmark_*] (bus file: TORO_BUSES env var, default config/toro_buses.yaml)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "toro_can/memory_bus.hpp"
#include "toro_canopen/bus_planner.hpp"
#include "toro_canopen/master.hpp"

using namespace toro::canopen;

namespace {

std::string busFile() {
  const char* e = std::getenv("TORO_BUSES");
  return e ? e : TORO_CANOPEN_DEFAULT_BUSES;
}

// Pure codec cost: what the master does per tick for 27 drives, without any bus.
void bmEncodeRpdosDecodeTpdos(benchmark::State& state) {
  const BusPlan plan = loadBusPlan(busFile());
  std::vector<DriveConfig> drives;
  for (const auto& b : plan.buses)
    for (const auto& d : b.drives) drives.push_back(d);
  std::vector<canfd_frame> tpdo(drives.size()), rpdo(drives.size());
  for (std::size_t i = 0; i < drives.size(); ++i)
    encodeTpdo(drives[i].nodeId, DriveTpdo{0x1237, 1000 * static_cast<int32_t>(i), -20, 17}, tpdo[i]);
  std::vector<double> tau(drives.size(), 3.0), q(drives.size()), dq(drives.size()), t(drives.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < drives.size(); ++i) {
      DriveTpdo p;
      decodeTpdo(tpdo[i], p);
      q[i] = drives[i].scaling.positionRad(p.position);
      dq[i] = drives[i].scaling.velocityRadS(p.velocity);
      t[i] = drives[i].scaling.torqueNm(p.torque);
      const double c = tau[i] > drives[i].torqueLimitNm ? drives[i].torqueLimitNm : tau[i];
      encodeRpdo(drives[i].nodeId, DriveRpdo{cw::kEnableOperationCmd, drives[i].scaling.torquePermille(c)},
                 FrameFormat::kFd, rpdo[i]);
    }
    benchmark::DoNotOptimize(rpdo.data());
    benchmark::DoNotOptimize(q.data());
    benchmark::ClobberMemory();
  }
  state.counters["drives"] = static_cast<double>(drives.size());
}
BENCHMARK(bmEncodeRpdosDecodeTpdos);

// Full master tick over in-memory buses: poll() (27 TPDOs) + command() (27 RPDOs + 5 SYNC).
// The TPDO injection by the peer endpoints is timed too (it is a bus write like the drives' own).
void bmMasterCycle(benchmark::State& state) {
  const BusPlan plan = loadBusPlan(busFile());
  std::vector<std::unique_ptr<toro::can::CanBus>> buses;
  std::vector<std::unique_ptr<toro::can::MemoryBus>> peers;
  std::vector<std::shared_ptr<toro::can::MemoryBusMedium>> media;
  for (std::size_t b = 0; b < plan.buses.size(); ++b) {
    media.push_back(toro::can::MemoryBusMedium::create(4096));
    buses.push_back(media.back()->attach(plan.buses[b].name));
    peers.push_back(media.back()->attach(plan.buses[b].name + "_drives"));
  }
  CanopenMaster m(plan, std::move(buses));
  auto now = std::chrono::steady_clock::time_point{} + std::chrono::seconds(10);
  m.start(now);
  std::vector<double> tau(m.jointCount(), 1.0);
  canfd_frame f, hb, imu, ft;
  toro::can::RxFrame sink;
  auto feed = [&] {
    for (std::size_t b = 0; b < plan.buses.size(); ++b) {
      for (const auto& d : plan.buses[b].drives) {
        encodeTpdo(d.nodeId, DriveTpdo{0x1237, 100, -20, 17}, f);
        peers[b]->send(f, FrameFormat::kFd);
      }
      for (const auto& s : plan.buses[b].sensors) {
        if (s.type == SensorType::kImu) {
          encodeImu(s.nodeId, ImuSample{}, imu);
          peers[b]->send(imu, FrameFormat::kFd);
        } else {
          encodeFt(s.nodeId, FtSample{}, ft);
          peers[b]->send(ft, FrameFormat::kFd);
        }
      }
    }
  };
  auto drain = [&] {
    for (auto& p : peers)
      while (p->receive(sink, std::chrono::nanoseconds{0}) == toro::can::CanStatus::kOk) {
      }
  };
  for (auto _ : state) {
    now += std::chrono::milliseconds(1);
    feed();
    if (now.time_since_epoch() % std::chrono::milliseconds(50) == std::chrono::milliseconds(0)) {
      for (std::size_t b = 0; b < plan.buses.size(); ++b) {
        for (const auto& d : plan.buses[b].drives) {
          encodeHeartbeat(d.nodeId, NmtState::kOperational, hb);
          peers[b]->send(hb, FrameFormat::kClassic);
        }
        for (const auto& s : plan.buses[b].sensors) {
          encodeHeartbeat(s.nodeId, NmtState::kOperational, hb);
          peers[b]->send(hb, FrameFormat::kClassic);
        }
      }
    }
    m.poll(now);
    benchmark::DoNotOptimize(m.command(tau, now));
    state.PauseTiming();
    drain();
    state.ResumeTiming();
  }
  state.counters["running"] = m.state() == MasterState::kRunning ? 1 : 0;
}
BENCHMARK(bmMasterCycle);

void printPlan() {
  const BusPlan plan = loadBusPlan(busFile());
  std::printf("bus plan %s at %.0f Hz, limit %.0f%%\n", plan.sourceFile.c_str(), plan.rateHz,
              100 * plan.loadLimit);
  std::printf("%-10s %6s %7s %12s %10s %8s %10s %7s\n", "bus", "drives", "sensors", "frames/tick", "bits nom",
              "bits dat", "us/tick", "load");
  std::size_t totalFrames = 0;
  const auto loads = computeBusLoad(plan);
  for (std::size_t i = 0; i < loads.size(); ++i) {
    const auto& l = loads[i];
    totalFrames += l.framesPerCycle;
    std::printf("%-10s %6zu %7zu %12zu %10.0f %8.0f %10.1f %6.1f%%\n", l.bus.c_str(),
                plan.buses[i].drives.size(), plan.buses[i].sensors.size(), l.framesPerCycle,
                l.cyclicBitsNominal, l.cyclicBitsData, l.busTimePerCycleUs, 100 * l.load);
  }
  std::printf("total cyclic frames per tick: %zu\n", totalFrames);
  try {
    checkBusLoad(plan);
    std::printf("load check: pass\n");
  } catch (const std::exception& e) {
    std::printf("load check: REFUSED: %s\n", e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  printPlan();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
