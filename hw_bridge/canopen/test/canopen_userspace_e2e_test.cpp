// End to end over the user-space CAN bus between two processes: the master (this process, with the
// bus hub) configures and enables three Cia402Drive models run by a forked emulator process, then
// exchanges torque commands and feedback through SYNC-driven PDOs.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <thread>

#include "toro_can/userspace_bus.hpp"
#include "toro_canopen/bus_emulator.hpp"
#include "toro_canopen/master.hpp"

using namespace toro::canopen;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

[[noreturn]] void runEmulator(const BusPlan& plan, toro::can::BusConfig cfg) {
  std::unique_ptr<toro::can::CanBus> bus;
  for (int i = 0; i < 1000 && !bus; ++i) {
    try {
      bus = toro::can::makeBus(cfg);
    } catch (const std::exception&) {
      std::this_thread::sleep_for(5ms);
    }
  }
  if (!bus) ::_exit(3);
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the test process
  BusDeviceSet devices(plan, 0);
  devices.powerOn(*bus, Clock::now());
  ImuSample imu;
  imu.quaternion[0] = 0.6;
  imu.quaternion[2] = -0.8;
  devices.sensor(0).setImu(imu);
  for (;;) {
    // Physics stand-in: joint i at 0.1 (i + 1) rad, measured torque echoes the applied one.
    for (std::size_t i = 0; i < devices.driveCount(); ++i)
      devices.setJointState(i, 0.1 * static_cast<double>(i + 1), -0.2, devices.appliedTorqueNm(i));
    devices.service(*bus, Clock::now(), 1ms);
  }
}

}  // namespace

TEST(CanopenUserSpaceE2E, MasterAndEmulatorInTwoProcesses) {
  const std::string busName = "e2e_" + std::to_string(::getpid());
  const std::string yaml = R"(
transport: userspace
timing: {drive_heartbeat_ms: 50, master_heartbeat_ms: 50, drive_consumer_timeout_ms: 1000,
         heartbeat_timeout_ms: 1000, pdo_timeout_ms: 500, sdo_timeout_ms: 500, enable_timeout_ms: 2000}
buses:
  - name: leg
    interface: )" + busName +
                           R"(
    drives:
      - {joint: a, node_id: 1, torque_limit_nm: 100, rated_torque_nm: 50}
      - {joint: b, node_id: 2, torque_limit_nm: 100, rated_torque_nm: 50, sign: -1}
      - {joint: c, node_id: 3, torque_limit_nm: 100, rated_torque_nm: 50}
    sensors:
      - {name: imu, type: imu, node_id: 40}
)";
  const BusPlan plan = parseBusPlan(yaml, "e2e.yaml");
  toro::can::BusConfig cfg = makeBusConfig(plan, 0);
  const pid_t pid = ::fork();  // before any thread (the hub) exists
  ASSERT_GE(pid, 0);
  if (pid == 0) runEmulator(plan, cfg);
  cfg.startHub = true;
  std::vector<std::unique_ptr<toro::can::CanBus>> buses;
  buses.push_back(toro::can::makeBus(cfg));
  auto* hub = static_cast<toro::can::UserSpaceBus&>(*buses[0]).hub();
  CanopenMaster m(plan, std::move(buses));
  // The emulator attaches asynchronously: retry the start-up configuration until it answers.
  bool configured = false;
  std::string lastError;
  for (int i = 0; i < 20 && !configured; ++i) {
    try {
      m.configure();
      configured = true;
    } catch (const std::exception& e) {
      lastError = e.what();
      std::this_thread::sleep_for(50ms);
    }
  }
  ASSERT_TRUE(configured) << lastError;
  m.start(Clock::now());
  const std::vector<double> tau = {10.0, 10.0, -20.0};
  CommandStatus last = CommandStatus::kNotStarted;
  for (int i = 0; i < 400 && !(m.state() == MasterState::kRunning && last == CommandStatus::kOk &&
                               m.feedback().torque[2] < -19.0);
       ++i) {
    std::this_thread::sleep_for(1ms);
    m.poll(Clock::now());
    last = m.command(tau, Clock::now());
  }
  EXPECT_EQ(m.state(), MasterState::kRunning);
  EXPECT_EQ(last, CommandStatus::kOk);
  // Feedback from the other process, through the plan's scaling both ways (encoder resolution
  // 2 pi / 524288 rad, torque resolution 1 per mille of 50 N·m).
  EXPECT_NEAR(m.feedback().position[0], 0.1, 1e-5);
  EXPECT_NEAR(m.feedback().position[1], 0.2, 1e-5) << "sign -1 applied on both sides";
  EXPECT_NEAR(m.feedback().velocity[2], -0.2, 1e-5);
  EXPECT_NEAR(m.feedback().torque[0], 10.0, 0.05);
  EXPECT_NEAR(m.feedback().torque[1], 10.0, 0.05);
  EXPECT_NEAR(m.feedback().torque[2], -20.0, 0.05);
  EXPECT_NEAR(m.imu(0).quaternion[2], -0.8, 1e-9);
  const auto s = hub->stats();
  EXPECT_GT(s.framesOnBus, 100u);
  EXPECT_EQ(s.framesDropped, 0u);
  ::kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
}
