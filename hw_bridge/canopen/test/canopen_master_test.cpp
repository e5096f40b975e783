// CanopenMaster against Cia402Drive models on in-memory buses: SDO start-up configuration, enable
// sequence, torque scaling/clamping/signs, NaN rejection, heartbeat loss, PDO timeout, drive fault,
// bus-off, explicit re-arm, safe-state outputs (with and without a fault), sensors, the NMT start
// handshake (stale pre-operational heartbeats, a lost NMT start), shutdown and destruction.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "toro/testing/errors.hpp"
#include "toro_can/memory_bus.hpp"
#include "toro_canopen/drive_model.hpp"
#include "toro_canopen/master.hpp"
#include "toro_canopen/sensor_device.hpp"

using namespace toro::canopen;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

const char* k_plan = R"(
rate_hz: 1000
timing: {drive_heartbeat_ms: 20, master_heartbeat_ms: 20, drive_consumer_timeout_ms: 100,
         heartbeat_timeout_ms: 60, pdo_timeout_ms: 5, sdo_timeout_ms: 1000, enable_timeout_ms: 50}
safe_state: SAFE
drive_defaults: {counts_per_rev: 524288, damping_nms_per_rad: 5}
buses:
  - name: bus_a
    interface: a
    drives:
      - {joint: j0, node_id: 1, torque_limit_nm: 100, rated_torque_nm: 50}
      - {joint: j1, node_id: 2, torque_limit_nm: 100, rated_torque_nm: 50, sign: -1}
  - name: bus_b
    interface: b
    drives:
      - {joint: j2, node_id: 1, torque_limit_nm: 10, rated_torque_nm: 5}
)";

struct BusEmu {
  std::unique_ptr<toro::can::MemoryBus> ep;
  std::vector<std::unique_ptr<Cia402Drive>> drives;
  int loseNmtStarts = 0;  // the next this many NMT start frames never reach the drives
  void pump(Clock::time_point now) {
    toro::can::RxFrame rx;
    OutFrame out[8];
    while (ep->receive(rx, 0ns) == toro::can::CanStatus::kOk) {
      if (loseNmtStarts > 0 && rx.id() == kNmtCobId && rx.frame.data[0] == 0x01) {
        --loseNmtStarts;
        continue;
      }
      for (auto& d : drives) {
        const std::size_t n = d->onFrame(rx.frame, rx.format, now, out, 8);
        for (std::size_t i = 0; i < n; ++i) ep->send(out[i].frame, out[i].format);
      }
    }
    for (auto& d : drives) {
      const std::size_t n = d->tick(now, out, 8);
      for (std::size_t i = 0; i < n; ++i) ep->send(out[i].frame, out[i].format);
    }
  }
};

class CanopenMasterTest : public ::testing::Test {
 protected:
  void build(const std::string& safe = "damping", uint32_t j1_device_type = 0x00020192,
             bool extra_node = false, const std::string& enable_timeout_ms = "50") {
    std::string text = k_plan;
    text.replace(text.find("SAFE"), 4, safe);
    text.replace(text.find("enable_timeout_ms: 50"), 21, "enable_timeout_ms: " + enable_timeout_ms);
    if (extra_node)
      text.replace(text.find("  - name: bus_b"), 0, "      - {joint: j3, node_id: 3, torque_limit_nm: 10}\n");
    plan_ = parseBusPlan(text, "test_plan.yaml");
    std::vector<std::unique_ptr<toro::can::CanBus>> eps;
    for (std::size_t b = 0; b < plan_.buses.size(); ++b) {
      media_.push_back(toro::can::MemoryBusMedium::create());
      eps.push_back(media_[b]->attach("master"));
      emus_.emplace_back();
      emus_[b].ep = media_[b]->attach("drives");
      for (const auto& d : plan_.buses[b].drives) {
        if (d.joint == "j3") continue;  // absent node
        DriveModelConfig c;
        c.nodeId = d.nodeId;
        if (d.joint == "j1") c.deviceType = j1_device_type;
        emus_[b].drives.push_back(std::make_unique<Cia402Drive>(c));
        OutFrame out[8];
        emus_[b].drives.back()->powerOn(t_, out, 8);
      }
    }
    master_ = std::make_unique<CanopenMaster>(plan_, std::move(eps));
  }
  Cia402Drive& drive(int joint) {
    static const std::pair<int, int> kWhere[] = {{0, 0}, {0, 1}, {1, 0}};
    return *emus_[kWhere[joint].first].drives[kWhere[joint].second];
  }
  void configureThreaded() {
    std::atomic<bool> stop{false};
    std::thread th([&] {
      while (!stop) {
        for (auto& e : emus_) e.pump(t_);
        std::this_thread::sleep_for(100us);
      }
    });
    try {
      master_->configure();
    } catch (...) {
      stop = true;
      th.join();
      throw;
    }
    stop = true;
    th.join();
  }
  CommandStatus step(const std::vector<double>& tau) {
    t_ += 1ms;
    const CommandStatus s = master_->command(tau, t_);
    for (auto& e : emus_) e.pump(t_);
    master_->poll(t_);
    return s;
  }
  CommandStatus stepSafe() {
    t_ += 1ms;
    const CommandStatus s = master_->commandSafeState(t_);
    for (auto& e : emus_) e.pump(t_);
    master_->poll(t_);
    return s;
  }
  // The drives run for `d` while the master reads nothing: their heartbeats queue up at the master.
  void devicesOnly(std::chrono::milliseconds d) {
    for (auto end = t_ + d; t_ < end;) {
      t_ += 1ms;
      for (auto& e : emus_) e.pump(t_);
    }
  }
  void bringUp() {
    configureThreaded();
    master_->start(t_);
    for (int i = 0; i < 10 && master_->state() != MasterState::kRunning; ++i) step(zero_);
    ASSERT_EQ(master_->state(), MasterState::kRunning);
  }

  Clock::time_point t_ = Clock::time_point{} + 1000s;
  BusPlan plan_;
  std::vector<std::shared_ptr<toro::can::MemoryBusMedium>> media_;
  std::vector<BusEmu> emus_;
  std::unique_ptr<CanopenMaster> master_;
  std::vector<double> zero_ = {0, 0, 0};
  char buf_[128];
};

}  // namespace

TEST_F(CanopenMasterTest, ConfigureProgramsDrives) {
  build();
  configureThreaded();
  EXPECT_EQ(master_->state(), MasterState::kConfigured);
  for (int j = 0; j < 3; ++j) {
    uint32_t v = 0;
    EXPECT_EQ(drive(j).modeOfOperation(), 10);
    ASSERT_TRUE(drive(j).readObject(0x1A00, 0, v));
    EXPECT_EQ(v, 4u);
    ASSERT_TRUE(drive(j).readObject(0x1A00, 3, v));
    EXPECT_EQ(v, 0x606C0020u);
    ASSERT_TRUE(drive(j).readObject(0x1600, 2, v));
    EXPECT_EQ(v, 0x60710010u);
    ASSERT_TRUE(drive(j).readObject(0x1017, 0, v));
    EXPECT_EQ(v, 20u);
    ASSERT_TRUE(drive(j).readObject(0x1016, 1, v));
    EXPECT_EQ(v, (127u << 16) | 100u);
    ASSERT_TRUE(drive(j).readObject(0x6072, 0, v));
    EXPECT_EQ(v, 2000u);  // limit / rated = 2 -> 2000 per mille
  }
}

TEST_F(CanopenMasterTest, ConfigureErrorsNameTheDevice) {
  build("damping", 0x00020191);
  // A device that is not CiA 402 is refused.
  toro::testing::expectErrorMentioning<std::runtime_error>([&] { configureThreaded(); },
                                                           {"joint 'j1' (node 2)", "0x1000"});
}

TEST_F(CanopenMasterTest, ConfigureTimesOutOnAbsentNode) {
  build("damping", 0x00020192, true);
  toro::testing::expectErrorMentioning<std::runtime_error>([&] { configureThreaded(); },
                                                           {"joint 'j3' (node 3)", "timeout 0x05040000"});
}

TEST_F(CanopenMasterTest, EnableSequenceAndTorqueScaling) {
  build();
  configureThreaded();
  master_->start(t_);
  EXPECT_EQ(master_->state(), MasterState::kEnabling);
  EXPECT_EQ(step({5, 5, 5}), CommandStatus::kEnabling);
  EXPECT_EQ(drive(0).appliedTorquePermille(), 0) << "no torque before the drives are enabled";
  for (int i = 0; i < 10 && master_->state() != MasterState::kRunning; ++i) step(zero_);
  ASSERT_EQ(master_->state(), MasterState::kRunning);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(drive(j).powerState(), PowerState::kOperationEnabled);
  // j0: 10 / 50 Nm -> 200 per mille; j1 (sign -1): -5 -> +100; j2: 1000 clamped to 10 -> 2000.
  EXPECT_EQ(step({10, -5, 1000}), CommandStatus::kOk);
  EXPECT_EQ(drive(0).appliedTorquePermille(), 200);
  EXPECT_EQ(drive(1).appliedTorquePermille(), 100);
  EXPECT_EQ(drive(2).appliedTorquePermille(), 2000);
  EXPECT_EQ(master_->clampedCommands(), 1u);
  // Feedback of j1 (sign -1): quarter turn, one turn/s, 250 per mille of 50 Nm.
  drive(1).setFeedback(131072, 524288, 250);
  step({10, -5, 1});
  EXPECT_NEAR(master_->feedback().position[1], -M_PI / 2, 1e-9);
  EXPECT_NEAR(master_->feedback().velocity[1], -2 * M_PI, 1e-9);
  EXPECT_NEAR(master_->feedback().torque[1], -12.5, 1e-9);
  EXPECT_EQ(master_->feedback().fresh[1], 1);
  EXPECT_EQ(master_->pdoAge(1, t_), 0ns);
}

TEST_F(CanopenMasterTest, NonFiniteCommandNeverReachesDrives) {
  build();
  bringUp();
  step({10, -5, 1});
  ASSERT_EQ(drive(0).appliedTorquePermille(), 200);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(step({nan, 1, 1}), CommandStatus::kRejectedNonFinite);
  // Nothing of the rejected vector is encoded, not even its finite entries: damping at zero speed.
  EXPECT_EQ(drive(0).appliedTorquePermille(), 0);
  EXPECT_EQ(drive(1).appliedTorquePermille(), 0);
  EXPECT_EQ(drive(2).appliedTorquePermille(), 0);
  EXPECT_EQ(step({1, std::numeric_limits<double>::infinity(), 1}), CommandStatus::kRejectedNonFinite);
  EXPECT_EQ(step({1, 1}), CommandStatus::kRejectedSize);
  EXPECT_EQ(master_->rejectedCommands(), 3u);
  EXPECT_EQ(master_->state(), MasterState::kRunning) << "a rejected command is reported, not latched";
  EXPECT_EQ(step({10, 0, 0}), CommandStatus::kOk);
  EXPECT_EQ(drive(0).appliedTorquePermille(), 200);
}

TEST_F(CanopenMasterTest, LostDriveLatchesFaultDampsOthersAndNeedsRearm) {
  build();
  bringUp();
  drive(0).setFeedback(0, 83443, 0);  // ~1 rad/s
  drive(2).setMuted(true);
  for (int i = 0; i < 7; ++i) step({10, 10, 1});
  ASSERT_EQ(master_->state(), MasterState::kFault);
  EXPECT_EQ(master_->firstFault().reasons, kFaultPdoTimeout);
  EXPECT_EQ(master_->firstFault().joint, 2);
  EXPECT_EQ(master_->firstFault().bus, 1);
  EXPECT_EQ(step({10, 10, 1}), CommandStatus::kSafeState);
  // Damping -5 N·m·s/rad x 1 rad/s = -5 N·m = -100 per mille of 50 N·m; j1 at rest: 0.
  EXPECT_EQ(drive(0).appliedTorquePermille(), -100);
  EXPECT_EQ(drive(1).appliedTorquePermille(), 0);
  for (int i = 0; i < 70; ++i) step(zero_);
  EXPECT_NE(master_->activeFaults() & kFaultHeartbeatLoss, 0u);
  EXPECT_GT(master_->heartbeatAge(2, t_), 60ms);
  char buf[128];
  EXPECT_STREQ(describeFaults(master_->activeFaults(), buf, sizeof buf), "heartbeat loss|PDO timeout");
  EXPECT_FALSE(master_->rearm(t_)) << "cause still present";
  drive(2).setMuted(false);
  for (int i = 0; i < 25; ++i) step(zero_);  // next heartbeat within 20 ms
  EXPECT_EQ(master_->state(), MasterState::kFault) << "faults stay latched until rearm";
  ASSERT_TRUE(master_->rearm(t_));
  EXPECT_EQ(master_->activeFaults(), 0u);
  for (int i = 0; i < 10 && master_->state() != MasterState::kRunning; ++i) step(zero_);
  EXPECT_EQ(master_->state(), MasterState::kRunning);
  EXPECT_EQ(step({10, 0, 0}), CommandStatus::kOk);
  EXPECT_EQ(drive(0).appliedTorquePermille(), 200);
}

TEST_F(CanopenMasterTest, DriveFaultResetOnRearm) {
  build();
  bringUp();
  drive(1).injectFault(0x2310);
  step(zero_);
  step(zero_);
  ASSERT_EQ(master_->state(), MasterState::kFault);
  EXPECT_NE(master_->activeFaults() & kFaultEmergency, 0u);
  EXPECT_NE(master_->activeFaults() & kFaultDrive, 0u);
  EXPECT_EQ(master_->firstFault().joint, 1);
  EXPECT_EQ(master_->drive(1).lastEmergencyCode, 0x2310);
  EXPECT_EQ(master_->drive(1).power, PowerState::kFault);
  step(zero_);
  EXPECT_EQ(master_->drive(1).lastControlword, cw::kDisableVoltage) << "a faulted drive is never re-enabled";
  ASSERT_TRUE(master_->rearm(t_));
  for (int i = 0; i < 10 && master_->state() != MasterState::kRunning; ++i) step(zero_);
  EXPECT_EQ(master_->state(), MasterState::kRunning);
  EXPECT_EQ(drive(1).powerState(), PowerState::kOperationEnabled);
  EXPECT_EQ(master_->drive(1).lastEmergencyCode, 0x0000) << "fault reset reported by EMCY 0000";
}

TEST_F(CanopenMasterTest, BusOffLatchesAndRecoversAfterRestart) {
  build();
  bringUp();
  media_[1]->setBusOff(true);
  step(zero_);
  ASSERT_EQ(master_->state(), MasterState::kFault);
  EXPECT_EQ(master_->firstFault().reasons, kFaultBusOff);
  EXPECT_EQ(master_->firstFault().bus, 1);
  EXPECT_FALSE(master_->rearm(t_));
  media_[1]->setBusOff(false);
  bool rearmed = false;
  for (int i = 0; i < 100 && !rearmed; ++i) {
    step(zero_);
    rearmed = master_->rearm(t_);
  }
  ASSERT_TRUE(rearmed);
  EXPECT_EQ(master_->bus(1).state(), toro::can::BusState::kErrorActive) << "restart acknowledged by rearm";
  for (int i = 0; i < 10 && master_->state() != MasterState::kRunning; ++i) step(zero_);
  EXPECT_EQ(master_->state(), MasterState::kRunning);
}

TEST_F(CanopenMasterTest, QuickStopSafeState) {
  build("quick_stop");
  bringUp();
  step({10, 10, 1});
  drive(2).setMuted(true);
  for (int i = 0; i < 8; ++i) step({10, 10, 1});
  ASSERT_EQ(master_->state(), MasterState::kFault);
  EXPECT_EQ(master_->drive(0).lastControlword, cw::kQuickStopCmd);
  EXPECT_EQ(drive(0).appliedTorquePermille(), 0);
  EXPECT_TRUE(drive(0).powerState() == PowerState::kQuickStopActive ||
              drive(0).powerState() == PowerState::kSwitchOnDisabled);
}

TEST_F(CanopenMasterTest, MasterSilenceFaultsDrivesThroughConsumerHeartbeat) {
  build();
  bringUp();
  // The master stops commanding (no heartbeat, no SYNC): the drives' 0x1016 consumer (100 ms) trips.
  for (int i = 0; i < 120; ++i) {
    t_ += 1ms;
    for (auto& e : emus_) e.pump(t_);
  }
  EXPECT_EQ(drive(0).lastEmergencyCode(), 0x8130);
  EXPECT_TRUE(drive(0).powerState() == PowerState::kFault ||
              drive(0).powerState() == PowerState::kFaultReactionActive);
}

// A one-bus plan parsed from `yaml` on an in-memory medium: the master's endpoint (for CanopenMaster)
// and the devices' endpoint.
struct OneBusPlan {
  OneBusPlan(const std::string& yaml, const std::string& file, const std::string& devices_name)
      : plan(parseBusPlan(yaml, file)) {
    master_endpoints.push_back(medium->attach("master"));
    devices = medium->attach(devices_name);
  }
  BusPlan plan;
  std::shared_ptr<toro::can::MemoryBusMedium> medium = toro::can::MemoryBusMedium::create();
  std::vector<std::unique_ptr<toro::can::CanBus>> master_endpoints;
  std::unique_ptr<toro::can::MemoryBus> devices;
};

// The sensors of the sensor tests (the last key of their bus): an IMU, node 40, and a force/torque
// sensor, node 41.
const std::string kImuAndFt = R"(    sensors:
      - {name: imu, type: imu, node_id: 40}
      - {name: ft, type: ft, node_id: 41}
)";

TEST(CanopenMasterSensors, ImuAndFtDecodedAndSupervised) {
  const std::string text = R"(
timing: {pdo_timeout_ms: 5}
buses:
  - name: torso
    interface: t
)" + kImuAndFt;
  OneBusPlan bus(text, "sensors.yaml", "sensors");
  auto& dev = bus.devices;
  CanopenMaster m(bus.plan, std::move(bus.master_endpoints));
  auto t = Clock::time_point{} + 10s;
  m.start(t);
  ImuSample s;
  s.quaternion[0] = std::sqrt(0.5);
  s.quaternion[3] = std::sqrt(0.5);
  s.gyro[2] = -0.25;
  FtSample f;
  f.force[2] = 400.5;
  canfd_frame fr;
  encodeImu(40, s, fr);
  dev->send(fr, FrameFormat::kFd);
  encodeFt(41, f, fr);
  dev->send(fr, FrameFormat::kFd);
  t += 1ms;
  m.poll(t);
  ASSERT_EQ(m.sensorCount(), 2u);
  EXPECT_EQ(m.sensorName(0), "imu");
  EXPECT_NEAR(m.imu(0).quaternion[3], std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(m.imu(0).gyro[2], -0.25, 1e-6);
  EXPECT_NEAR(m.ft(1).force[2], 400.5, 1e-3);
  EXPECT_EQ(m.sensorStatus(0).pdoCount, 1u);
  EXPECT_EQ(m.state(), MasterState::kRunning) << "no drives: running once started";
  t += 6ms;
  m.poll(t);
  EXPECT_EQ(m.state(), MasterState::kFault);
  EXPECT_EQ(m.firstFault().reasons, kFaultPdoTimeout);
  EXPECT_EQ(m.firstFault().sensor, 0);
}

TEST(CanopenMasterSensors, SensorDevicesConfiguredAndStreaming) {
  const std::string text = R"(
timing: {drive_heartbeat_ms: 20, master_heartbeat_ms: 20, heartbeat_timeout_ms: 60, pdo_timeout_ms: 5, sdo_timeout_ms: 1000}
buses:
  - name: torso
    interface: t
    drives:
      - {joint: waist_yaw, node_id: 1, torque_limit_nm: 100}
)" + kImuAndFt;
  OneBusPlan bus(text, "torso.yaml", "devices");
  auto& ep = bus.devices;
  Cia402Drive drive(DriveModelConfig{.nodeId = 1});
  CanSensorDevice imu(SensorDeviceConfig{.nodeId = 40, .type = SensorType::kImu});
  CanSensorDevice ft(SensorDeviceConfig{.nodeId = 41, .type = SensorType::kForceTorque});
  ImuSample s;
  s.quaternion[0] = 0.6;
  s.quaternion[1] = 0.8;
  s.accel[2] = 9.81;
  imu.setImu(s);
  FtSample w;
  w.force[2] = -392.0;
  w.torque[0] = 1.25;
  ft.setFt(w);
  auto t = Clock::time_point{} + 100s;
  auto pump = [&](Clock::time_point now) {
    toro::can::RxFrame rx;
    OutFrame out[8];
    auto emit = [&](std::size_t n) {
      for (std::size_t i = 0; i < n; ++i) ep->send(out[i].frame, out[i].format);
    };
    while (ep->receive(rx, 0ns) == toro::can::CanStatus::kOk) {
      emit(drive.onFrame(rx.frame, rx.format, now, out, 8));
      emit(imu.onFrame(rx.frame, rx.format, now, out, 8));
      emit(ft.onFrame(rx.frame, rx.format, now, out, 8));
    }
    emit(drive.tick(now, out, 8));
    emit(imu.tick(now, out, 8));
    emit(ft.tick(now, out, 8));
  };
  OutFrame boot[8];
  drive.powerOn(t, boot, 8);
  imu.powerOn(t, boot, 8);
  ft.powerOn(t, boot, 8);
  CanopenMaster m(bus.plan, std::move(bus.master_endpoints));
  std::atomic<bool> stop{false};
  std::thread th([&] {
    while (!stop) {
      pump(t);
      std::this_thread::sleep_for(100us);
    }
  });
  m.configure();
  stop = true;
  th.join();
  EXPECT_EQ(imu.heartbeatMs(), 20);
  EXPECT_EQ(ft.heartbeatMs(), 20);
  m.start(t);
  const std::vector<double> zero = {0.0};
  for (int i = 0; i < 200; ++i) {
    t += 1ms;
    m.command(zero, t);
    pump(t);
    m.poll(t);
  }
  EXPECT_EQ(m.state(), MasterState::kRunning) << "sensor heartbeats and PDOs keep the master healthy";
  EXPECT_NEAR(m.imu(0).quaternion[1], 0.8, 1e-9);
  EXPECT_NEAR(m.imu(0).accel[2], 9.81, 1e-5);
  EXPECT_GT(m.imu(0).sequence, 100);
  EXPECT_NEAR(m.ft(1).force[2], -392.0, 1e-3);
  EXPECT_NEAR(m.ft(1).torque[0], 1.25, 1e-4);
  ft.setMuted(true);
  for (int i = 0; i < 7; ++i) {
    t += 1ms;
    m.command(zero, t);
    pump(t);
    m.poll(t);
  }
  EXPECT_EQ(m.state(), MasterState::kFault);
  EXPECT_EQ(m.firstFault().sensor, 1);
  EXPECT_EQ(m.firstFault().reasons, kFaultPdoTimeout);
}

// Pre-operational heartbeats the drives produced while the master was busy elsewhere (e.g. the SDO
// configuration of the other buses) are still queued when the master sends NMT start: reading them
// afterwards is not a fault, and the master runs without any re-arm.
TEST_F(CanopenMasterTest, StalePreOperationalHeartbeatsAfterStartAreNoFault) {
  build();
  configureThreaded();
  devicesOnly(45ms);  // two pre-operational heartbeats per drive (20 ms) queued at the master
  ASSERT_GT(media_[0]->framesOnBus(), 0u);
  master_->start(t_);
  for (int i = 0; i < 10 && master_->state() != MasterState::kRunning; ++i) step(zero_);
  ASSERT_EQ(master_->state(), MasterState::kRunning)
      << describeFaults(master_->activeFaults(), buf_, sizeof buf_);
  EXPECT_GE(master_->staleHeartbeats(), 3u);
  for (int i = 0; i < 100; ++i) step(zero_);  // operational heartbeats from now on
  EXPECT_EQ(master_->state(), MasterState::kRunning);
  EXPECT_EQ(master_->nmtStartResends(), 0u);
}

// Once a device reported operational, a pre-operational heartbeat is a fault again.
TEST_F(CanopenMasterTest, PreOperationalAfterOperationalIsAFault) {
  build();
  bringUp();
  for (int i = 0; i < 30; ++i) step(zero_);  // an operational heartbeat of every drive
  auto probe = media_[0]->attach("probe");
  canfd_frame f;
  encodeHeartbeat(2, NmtState::kPreOperational, f);  // j1 (node 2 on bus a) says it left operational
  probe->send(f, FrameFormat::kClassic);
  step(zero_);
  ASSERT_EQ(master_->state(), MasterState::kFault);
  EXPECT_NE(master_->activeFaults() & kFaultNmtState, 0u);
  EXPECT_EQ(master_->firstFault().joint, 1);
}

// The NMT start is lost on bus a: its drives stay pre-operational; once the heartbeat timeout has
// passed the master sends them NMT start again (node-addressed) and they come up.
TEST_F(CanopenMasterTest, LostNmtStartIsSentAgain) {
  build("damping", 0x00020192, false, "500");
  configureThreaded();
  emus_[0].loseNmtStarts = 1;
  master_->start(t_);
  for (int i = 0; i < 200 && master_->state() != MasterState::kRunning; ++i) step(zero_);
  ASSERT_EQ(master_->state(), MasterState::kRunning)
      << describeFaults(master_->activeFaults(), buf_, sizeof buf_);
  EXPECT_EQ(master_->nmtStartResends(), 2u) << "one per node of bus a";
  EXPECT_EQ(drive(0).nmtState(), NmtState::kOperational);
  EXPECT_EQ(drive(1).nmtState(), NmtState::kOperational);
}

// A drive that never enters operational: NMT start is re-sent a bounded number of times, then the
// master latches an NMT-state fault naming the drive.
TEST_F(CanopenMasterTest, DeviceStayingPreOperationalFaultsAfterBoundedResends) {
  build("damping", 0x00020192, false, "5000");
  configureThreaded();
  emus_[1].loseNmtStarts = 1 + CanopenMaster::kNmtStartResends;
  master_->start(t_);
  for (int i = 0; i < 400 && master_->state() != MasterState::kFault; ++i) step(zero_);
  ASSERT_EQ(master_->state(), MasterState::kFault);
  EXPECT_EQ(master_->firstFault().reasons, kFaultNmtState)
      << describeFaults(master_->firstFault().reasons, buf_, sizeof buf_);
  EXPECT_EQ(master_->firstFault().joint, 2);
  EXPECT_EQ(master_->nmtStartResends(), static_cast<uint64_t>(CanopenMaster::kNmtStartResends));
  EXPECT_EQ(drive(2).nmtState(), NmtState::kPreOperational);
  EXPECT_GE(t_ - Clock::time_point{} - 1000s, 3 * 60ms) << "not before the resends had their time";
}

// The caller's own safe mode (e.g. its command watchdog): damping -kd*dq to the enabled drives
// without a fault; a later command() sends torques again.
TEST_F(CanopenMasterTest, SafeStateWithoutFault) {
  build();
  bringUp();
  drive(0).setFeedback(0, 83443, 0);  // ~1 rad/s
  step({10, -5, 1});
  EXPECT_EQ(stepSafe(), CommandStatus::kSafeState);
  EXPECT_EQ(drive(0).appliedTorquePermille(), -100);  // -5 N·m·s/rad x 1 rad/s of 50 N·m rated
  EXPECT_EQ(drive(1).appliedTorquePermille(), 0);
  EXPECT_EQ(drive(2).appliedTorquePermille(), 0);
  for (int i = 0; i < 50; ++i) stepSafe();
  EXPECT_EQ(master_->state(), MasterState::kRunning) << "no fault latched";
  EXPECT_EQ(master_->activeFaults(), 0u);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(drive(j).powerState(), PowerState::kOperationEnabled);
  EXPECT_EQ(step({10, -5, 1}), CommandStatus::kOk);
  EXPECT_EQ(drive(0).appliedTorquePermille(), 200);
}

TEST_F(CanopenMasterTest, SafeStateWithoutFaultQuickStopPlanHoldsZeroTorque) {
  build("quick_stop");
  bringUp();
  drive(0).setFeedback(0, 83443, 0);
  step({10, -5, 1});
  ASSERT_EQ(drive(0).appliedTorquePermille(), 200);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(stepSafe(), CommandStatus::kSafeState);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(drive(j).appliedTorquePermille(), 0);
    EXPECT_EQ(drive(j).powerState(), PowerState::kOperationEnabled);
  }
  EXPECT_EQ(master_->state(), MasterState::kRunning);
}

TEST_F(CanopenMasterTest, SafeStateBeforeStartAndWhileEnabling) {
  build();
  configureThreaded();
  EXPECT_EQ(master_->commandSafeState(t_), CommandStatus::kNotStarted);
  master_->start(t_);
  EXPECT_EQ(stepSafe(), CommandStatus::kEnabling);
  for (int i = 0; i < 10 && master_->state() != MasterState::kRunning; ++i) stepSafe();
  EXPECT_EQ(master_->state(), MasterState::kRunning) << "the enable sequence goes on in the safe state";
}

// Shutdown: disable voltage reaches every drive (committed by the SYNC that follows), then NMT
// pre-operational: no torque, no more TPDOs.
TEST_F(CanopenMasterTest, ShutdownDisablesDrivesAndLeavesOperational) {
  build();
  bringUp();
  step({10, -5, 1});
  ASSERT_EQ(drive(0).appliedTorquePermille(), 200);
  master_->shutdown();
  EXPECT_EQ(master_->state(), MasterState::kConfigured);
  for (auto& e : emus_) e.pump(t_);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(drive(j).powerState(), PowerState::kSwitchOnDisabled) << j;
    EXPECT_EQ(drive(j).nmtState(), NmtState::kPreOperational) << j;
    EXPECT_EQ(drive(j).appliedTorquePermille(), 0) << j;
  }
  EXPECT_EQ(master_->command(zero_, t_), CommandStatus::kNotStarted);
  // A SYNC from elsewhere gets no TPDO answer any more.
  auto probe = media_[0]->attach("probe");
  canfd_frame sync;
  encodeSync(sync);
  probe->send(sync, FrameFormat::kClassic);
  emus_[0].pump(t_);
  toro::can::RxFrame rx;
  while (probe->receive(rx, 0ns) == toro::can::CanStatus::kOk)
    EXPECT_NE(rx.id() & 0x780u, 0x180u) << "TPDO after shutdown: id " << rx.id();
}

TEST_F(CanopenMasterTest, DestroyingAStartedMasterShutsTheDrivesDown) {
  build();
  bringUp();
  step({10, -5, 1});
  ASSERT_EQ(drive(1).appliedTorquePermille(), 100);
  master_.reset();
  for (auto& e : emus_) e.pump(t_);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(drive(j).powerState(), PowerState::kSwitchOnDisabled) << j;
    EXPECT_EQ(drive(j).nmtState(), NmtState::kPreOperational) << j;
    EXPECT_EQ(drive(j).appliedTorquePermille(), 0) << j;
  }
}

TEST_F(CanopenMasterTest, DestroyingAnUnstartedMasterSendsNothing) {
  build();
  configureThreaded();
  for (auto& e : emus_) e.pump(t_);  // the configuration's answers
  auto probe = media_[0]->attach("probe");
  master_.reset();
  toro::can::RxFrame rx;
  EXPECT_NE(probe->receive(rx, 0ns), toro::can::CanStatus::kOk) << "frame id " << rx.id();
}
