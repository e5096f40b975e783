// End to end over the user-space CAN bus between two processes: the master (this process, with the
// bus hub) configures and enables three Cia402Drive models run by a forked emulator process, then
// exchanges torque commands and feedback through SYNC-driven PDOs.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <thread>

#include "toro_can/userspace_bus.hpp"
#include "toro_canopen/drive_model.hpp"
#include "toro_canopen/master.hpp"

using namespace toro::canopen;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

[[noreturn]] void runEmulator(toro::can::BusConfig cfg) {
  std::unique_ptr<toro::can::CanBus> bus;
  for (int i = 0; i < 1000 && !bus; ++i) {
    try {
      bus = toro::can::makeBus(cfg);
    } catch (const std::exception&) {
      std::this_thread::sleep_for(5ms);
    }
  }
  if (!bus) ::_exit(3);
  std::vector<std::unique_ptr<Cia402Drive>> drives;
  OutFrame out[8];
  for (uint8_t n = 1; n <= 3; ++n) {
    DriveModelConfig c;
    c.nodeId = n;
    drives.push_back(std::make_unique<Cia402Drive>(c));
    const std::size_t k = drives.back()->powerOn(Clock::now(), out, 8);
    for (std::size_t i = 0; i < k; ++i) bus->send(out[i].frame, out[i].format);
  }
  toro::can::RxFrame rx;
  for (;;) {
    const toro::can::CanStatus s = bus->receive(rx, 1ms);
    if (s == toro::can::CanStatus::Closed) ::_exit(0);
    const auto now = Clock::now();
    for (auto& d : drives) {
      // Physics stand-in: the feedback echoes the applied torque so the master can see it.
      d->setFeedback(1000 * d->nodeId(), -50 * d->nodeId(), d->appliedTorquePermille());
      std::size_t k = s == toro::can::CanStatus::Ok ? d->onFrame(rx.frame, rx.format, now, out, 8) : 0;
      k += d->tick(now, out + k, 8 - k);
      for (std::size_t i = 0; i < k; ++i) bus->send(out[i].frame, out[i].format);
    }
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
)";
  const BusPlan plan = parseBusPlan(yaml, "e2e.yaml");
  toro::can::BusConfig cfg = makeBusConfig(plan, 0);
  const pid_t pid = ::fork();  // before any thread (the hub) exists
  ASSERT_GE(pid, 0);
  if (pid == 0) runEmulator(cfg);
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
  CommandStatus last = CommandStatus::NotStarted;
  for (int i = 0; i < 400 && !(m.state() == MasterState::Running && last == CommandStatus::Ok &&
                               m.feedback().torque[2] < -19.0);
       ++i) {
    std::this_thread::sleep_for(1ms);
    m.poll(Clock::now());
    last = m.command(tau, Clock::now());
  }
  EXPECT_EQ(m.state(), MasterState::Running);
  EXPECT_EQ(last, CommandStatus::Ok);
  // Feedback from the other process: position 1000 counts x node, torque echoes the command.
  const double cpr = 524288.0 / (2 * M_PI);
  EXPECT_NEAR(m.feedback().position[0], 1000 / cpr, 1e-12);
  EXPECT_NEAR(m.feedback().position[1], -2000 / cpr, 1e-12) << "sign -1";
  EXPECT_NEAR(m.feedback().torque[0], 10.0, 1e-9);
  EXPECT_NEAR(m.feedback().torque[1], 10.0, 1e-9) << "sign applied both ways";
  EXPECT_NEAR(m.feedback().torque[2], -20.0, 1e-9);
  const auto s = hub->stats();
  EXPECT_GT(s.framesOnBus, 100u);
  EXPECT_EQ(s.framesDropped, 0u);
  ::kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
}
