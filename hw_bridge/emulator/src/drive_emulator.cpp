// The drive emulator (see hw_bridge/emulator/main.cpp for what it plays and how it steps).
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <vector>

#include "toro/bridge/truth_msg.hpp"
#include "toro/core/robot_layout.hpp"
#include "toro/core/shutdown.hpp"
#include "toro/hw_bridge/bus_setup.hpp"
#include "toro/hw_bridge/drive_emulator.hpp"
#include "toro/node/runtime.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro/sim/bullet_world_plant.hpp"
#include "toro/sim/placeholder_plant.hpp"
#include "toro/sim/truth_columns.hpp"
#include "toro/sim/world_config.hpp"
#include "toro_can/userspace_bus.hpp"
#include "toro_canopen/bus_emulator.hpp"
#include "toro_canopen/cia301.hpp"
#include "toro_canopen/pdo.hpp"

namespace toro::hw_bridge {
namespace {

using Clock = std::chrono::steady_clock;
using Settings = EmulatorSettings;

std::unique_ptr<sim::Plant> makePlant(const NodeOptions& o, const Settings& s) {
  if (s.placeholder)
    return std::make_unique<sim::PlaceholderJointPlant>(sim::PlaceholderJointPlant::Config{});
  try {
    const auto scenario = sim::loadScenario(sim::resolveScenarioPath(o.scenario));
    const auto physics =
        core::loadConfig<sim::PhysicsConfig>(s.physics.empty() ? sim::defaultPhysicsConfigPath() : s.physics);
    return sim::makeBulletWorldPlant(scenario, physics);
  } catch (const sim::WorldConfigError& e) {
    throw std::invalid_argument(e.what());
  }
}

class DriveEmulator {
 public:
  DriveEmulator(const NodeOptions& o, canopen::BusPlan plan)
      : rt_(o),
        plan_(std::move(plan)),
        settings_(emulatorSettingsFrom(o, plan_)),
        plant_(makePlant(o, settings_)) {
    if (plant_->numJoints() != kNumJoints)
      throw std::invalid_argument("drive_emulator: plant has the wrong joint count");
    plant_->sizeReadout(readout_);
    tau_.assign(kNumJoints, 0.0);
    tau_tick_.assign(kNumJoints, -1.0);
    // The world first (slow), the buses last: hw_bridge waits for the hubs.
    for (std::size_t b = 0; b < plan_.buses.size(); ++b) {
      auto cfg = canopen::makeBusConfig(plan_, b);
      cfg.startHub = true;
      Bus bus{can::makeBus(cfg),  nullptr, canopen::BusDeviceSet(plan_, b), {}, {}, {}, false,
              Clock::time_point{}};
      bus.hub = dynamic_cast<can::UserSpaceBus*>(bus.bus.get());
      if (!bus.hub) {
        throw std::invalid_argument(
            plan_.sourceFile + ": transport is socketcan: the drive emulator plays user-space buses only");
      }
      for (std::size_t i = 0; i < bus.devices.driveCount(); ++i) {
        const auto& name = bus.devices.driveConfig(i).joint;
        const auto it = std::find(kJointNames.begin(), kJointNames.end(), name);
        bus.joint.push_back(static_cast<int>(it - kJointNames.begin()));
      }
      for (std::size_t i = 0; i < bus.devices.sensorCount(); ++i) {
        bus.contact.push_back(contactOfSensor(bus.devices.sensorConfig(i).name));
      }
      bus.held.resize(64);
      buses_.push_back(std::move(bus));
    }
    if (plant_->hasGroundTruth()) {
      truth_writer_ =
          rt_.participant().makeWriter<msg::GroundTruth>(dds::topics::kGroundTruth, rt_.periodicProfile());
    }
    if (!o.run_dir.empty()) {
      openRecording(o.run_dir + "/recording");
      openControlSocket(o.run_dir + "/drive_emulator.ctl");
    }
    status_.reserve(256);
    std::cerr << "drive_emulator: " << plant_->describe() << "\ndrive_emulator: " << describePlan(plan_)
              << "\n";
  }

  ~DriveEmulator() {
    if (ctl_fd_ >= 0) {
      ::close(ctl_fd_);
      ::unlink(ctl_path_.c_str());
    }
  }

  int run() {
    const auto start = Clock::now();
    for (auto& b : buses_) b.devices.powerOn(*b.bus, start);
    plant_->read(readout_);
    publishFeedback();
    auto last_tick = start;
    while (!shutdownRequested()) {
      const auto now = Clock::now();
      std::size_t got = 0;
      for (auto& b : buses_) got += receive(b, now);
      if (anySyncPending() &&
          (allSyncPending() || now - firstSync() > std::chrono::nanoseconds(settings_.sync_gather_ns))) {
        step(now);
      }
      if (now - last_tick >= std::chrono::milliseconds(1)) {
        last_tick = now;
        for (auto& b : buses_) tickDevices(b, now);
        applyScheduledFaults(std::chrono::duration<double>(now - start).count());
        pollControlSocket();
        if (++loops_ % 100 == 0) {
          refreshStatus();
          rt_.publishHealth(msg::PROCESS_RUNNING, 0, steps_, steps_, status_);
        }
        rt_.pollOperatorRequests([](const msg::OperatorRequest&) {});
      }
      if (got == 0) waitForWork(last_tick + std::chrono::milliseconds(1));
    }
    refreshStatus();
    rt_.finish(msg::PROCESS_STOPPING, 0, steps_, steps_, status_);
    if (recorder_) recorder_->sync();
    std::cerr << "drive_emulator: stopped after " << steps_ << " steps (" << status_ << ")\n";
    return 0;
  }

 private:
  struct Bus {
    std::unique_ptr<can::CanBus> bus;
    can::UserSpaceBus* hub;
    canopen::BusDeviceSet devices;
    std::vector<int> joint;    // robot joint of each drive
    std::vector<int> contact;  // contact of each sensor (-1: IMU)
    std::vector<canopen::OutFrame> held;
    bool sync_pending;
    Clock::time_point sync_at;
    std::uint64_t syncs_seen = 0;  // SYNCs read from this bus (the n-th belongs to step n)
    // The bridge tick of the last SYNC at which this bus's drives committed their RPDOs (-1: none yet):
    // the tick whose torque they apply. Behind the step's tick when the bus's SYNC came late.
    double committed_tick = -1.0;
  };

  // Sleeps until a bus that is being read has a frame, the SYNC gather ends, or `next_tick` (the
  // devices' 1 ms tick). The buses that hold a SYNC are not read until the step, so their sockets are
  // left out (they stay readable). Was a 20 us sleep loop: ~85 % of a core, on a 2-core machine that
  // runs the whole stack, the CPU the controllers needed. Bounded: one ppoll, at most 1 ms.
  void waitForWork(Clock::time_point next_tick) noexcept {
    std::array<pollfd, 16> fds{};
    nfds_t n = 0;
    for (const auto& b : buses_) {
      if (b.sync_pending) continue;
      const int fd = b.bus->pollFd();
      if (fd < 0) {  // a bus without a descriptor: poll it again shortly
        timespec ts{0, 20'000};
        clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, nullptr);
        return;
      }
      fds[n++] = pollfd{fd, POLLIN, 0};
    }
    auto until = next_tick;
    if (anySyncPending())
      until = std::min(until, firstSync() + std::chrono::nanoseconds(settings_.sync_gather_ns));
    const auto left = std::max(until - Clock::now(), Clock::duration::zero());
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    const timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
    ::ppoll(fds.data(), n, &ts, nullptr);
  }

  bool anySyncPending() const noexcept {
    return std::any_of(buses_.begin(), buses_.end(), [](const Bus& b) { return b.sync_pending; });
  }
  // Every bus that can carry a SYNC has one (a bus in bus-off carries none).
  bool allSyncPending() const noexcept {
    return std::all_of(buses_.begin(), buses_.end(), [](const Bus& b) {
      return b.sync_pending || b.bus->state() == can::BusState::kBusOff;
    });
  }
  Clock::time_point firstSync() const noexcept {
    auto t = Clock::time_point::max();
    for (const auto& b : buses_) {
      if (b.sync_pending) t = std::min(t, b.sync_at);
    }
    return t;
  }

  // Every frame but SYNC goes to the devices at once; SYNC is held for the step, and the bus is not
  // read further until that step: the frames behind it (the next cycle's RPDOs and SYNC) belong to
  // the next step. So a backlog (the emulator late on a loaded machine) is worked off one cycle per
  // step on all buses together, never one step per bus and SYNC. Bounded: 256 frames.
  std::size_t receive(Bus& b, Clock::time_point now) noexcept {
    std::size_t n = 0;
    can::RxFrame rx;
    canopen::OutFrame out[8];
    while (n < 256 && !b.sync_pending &&
           b.bus->receive(rx, std::chrono::nanoseconds(0)) == can::CanStatus::kOk) {
      ++n;
      if (rx.frame.can_id & CAN_ERR_FLAG) continue;  // the devices see the medium, not error frames
      if ((rx.frame.can_id & CAN_SFF_MASK) == 0x080 && rx.frame.len == 0) {
        if (++b.syncs_seen <= steps_) {
          // The step of this SYNC was taken without it (gather timeout: the bus was late): the
          // drives commit and answer now, with the state after that step; the bus is in step with
          // the others again once it has caught up (one late SYNC per step it missed). Holding it
          // for the next step instead (before) left the bus one step behind the others for good:
          // its drives applied every command one step late and the tick labels drifted.
          ++late_syncs_;
          answerSync(b, now);
          b.committed_tick = static_cast<double>(b.syncs_seen - 1);
          continue;
        }
        b.sync_pending = true;
        b.sync_at = now;
        break;
      }
      for (std::size_t i = 0; i < b.devices.driveCount(); ++i) {
        send(b, out, b.devices.drive(i).onFrame(rx.frame, rx.format, now, out, 8));
      }
      for (std::size_t i = 0; i < b.devices.sensorCount(); ++i) {
        send(b, out, b.devices.sensor(i).onFrame(rx.frame, rx.format, now, out, 8));
      }
    }
    return n;
  }

  // A SYNC outside a step: the drives commit their RPDOs and answer, the sensors answer, all with the
  // current state (the drive objects and sensor samples hold the state after the last step).
  void answerSync(Bus& b, Clock::time_point now) noexcept {
    canfd_frame sync{};
    canopen::encodeSync(sync);
    canopen::OutFrame out[8];
    for (std::size_t i = 0; i < b.devices.driveCount(); ++i)
      send(b, out, b.devices.drive(i).onFrame(sync, can::FrameFormat::kClassic, now, out, 8));
    for (std::size_t i = 0; i < b.devices.sensorCount(); ++i)
      send(b, out, b.devices.sensor(i).onFrame(sync, can::FrameFormat::kClassic, now, out, 8));
  }

  // out[0..n) in order with one CanBus::sendBatch per 64 frames; every refused frame is a send failure.
  void send(Bus& b, const canopen::OutFrame* out, std::size_t n) noexcept {
    std::array<can::CanStatus, 64> status;
    for (std::size_t i = 0; i < n; i += status.size()) {
      const std::size_t m = std::min(status.size(), n - i);
      send_failures_ += m - b.bus->sendBatch(out + i, m, status.data());
    }
  }

  void tickDevices(Bus& b, Clock::time_point now) noexcept {
    canopen::OutFrame out[8];
    for (std::size_t i = 0; i < b.devices.driveCount(); ++i)
      send(b, out, b.devices.drive(i).tick(now, out, 8));
    for (std::size_t i = 0; i < b.devices.sensorCount(); ++i)
      send(b, out, b.devices.sensor(i).tick(now, out, 8));
  }

  // One physics period: commit RPDOs (the drives see SYNC), step with the applied torques, answer
  // with the state after the step, i.e. the state at the end of the period, sampled just before the
  // next SYNC. Real CiA 402 drives sample at the SYNC, one period earlier: the emulator's plant is one
  // period ahead of real hardware, which makes up for the emulation's own latency (hubs, physics, a
  // shared CPU): answering at the SYNC (tried) put the answers ~0.7 ms after the SYNC with a state
  // one period older, and the balance chain fell on this 2-core machine. Real-time safe: no
  // allocation.
  void step(Clock::time_point now) noexcept {
    canfd_frame sync{};
    canopen::encodeSync(sync);
    for (auto& b : buses_) {
      std::size_t held = 0;
      if (b.sync_pending) {
        for (std::size_t i = 0; i < b.devices.driveCount(); ++i) {
          held += b.devices.drive(i).onFrame(sync, can::FrameFormat::kClassic, now, b.held.data() + held,
                                             std::min<std::size_t>(8, b.held.size() - held));
        }
      }
      held_count_[&b - buses_.data()] = held;
      if (b.sync_pending) b.committed_tick = static_cast<double>(b.syncs_seen - 1);
      for (std::size_t i = 0; i < b.devices.driveCount(); ++i) {
        tau_[static_cast<std::size_t>(b.joint[i])] = b.devices.appliedTorqueNm(i);
        tau_tick_[static_cast<std::size_t>(b.joint[i])] = b.committed_tick;
      }
    }
    const auto t0 = monotonicNs();
    plant_->step(tau_);
    plant_->read(readout_);
    const auto dt = monotonicNs() - t0;
    rt_.stepStats().record(dt);
    max_step_ns_ = std::max(max_step_ns_, dt);
    ++steps_;
    // A bus in bus-off carries no SYNC: it is in step again with its first SYNC after bus-on.
    for (auto& b : buses_) {
      if (b.bus->state() == can::BusState::kBusOff) b.syncs_seen = steps_;
    }
    publishFeedback();
    plant_->readGroundTruth(truth_);  // once per step, for the topic and the recording
    publishTruth();
    for (auto& b : buses_) {
      if (!b.sync_pending) continue;
      b.sync_pending = false;
      // The TPDOs were encoded at SYNC with the state before the step: re-encode the feedback fields.
      for (std::size_t k = 0; k < held_count_[&b - buses_.data()]; ++k) {
        auto& f = b.held[k];
        for (std::size_t i = 0; i < b.devices.driveCount(); ++i) {
          auto& d = b.devices.drive(i);
          canopen::DriveTpdo p;
          if (f.frame.can_id == canopen::tpdoCobId(1, d.nodeId()) && canopen::decodeTpdo(f.frame, p)) {
            uint32_t v = 0;
            d.readObject(0x6064, 0, v);
            p.position = static_cast<int32_t>(v);
            d.readObject(0x606C, 0, v);
            p.velocity = static_cast<int32_t>(v);
            d.readObject(0x6077, 0, v);
            p.torque = static_cast<int16_t>(v);
            canopen::encodeTpdo(d.nodeId(), p, f.frame);
          }
        }
      }
      // The sensors' answers behind the drives' (the order they always had), then the bus's whole
      // answer in one sendBatch: one system call and one hub wake-up instead of one per frame.
      std::size_t n = held_count_[&b - buses_.data()];
      for (std::size_t i = 0; i < b.devices.sensorCount(); ++i) {
        n += b.devices.sensor(i).onFrame(sync, can::FrameFormat::kClassic, now, b.held.data() + n,
                                         std::min<std::size_t>(8, b.held.size() - n));
      }
      send(b, b.held.data(), n);
    }
    if (recorder_) recordRow();
  }

  // Plant readout -> drive objects and sensor samples (sensor frame = contact frame / imu frame).
  void publishFeedback() noexcept {
    canopen::ImuSample imu;
    imu.quaternion[0] = readout_.imu_orientation.w;
    imu.quaternion[1] = readout_.imu_orientation.x;
    imu.quaternion[2] = readout_.imu_orientation.y;
    imu.quaternion[3] = readout_.imu_orientation.z;
    imu.gyro[0] = readout_.imu_angular_velocity.x;
    imu.gyro[1] = readout_.imu_angular_velocity.y;
    imu.gyro[2] = readout_.imu_angular_velocity.z;
    imu.accel[0] = readout_.imu_linear_acceleration.x;
    imu.accel[1] = readout_.imu_linear_acceleration.y;
    imu.accel[2] = readout_.imu_linear_acceleration.z;
    imu.status = 1;
    imu.sequence = static_cast<uint16_t>(steps_);
    imu.sensorTimeUs = static_cast<uint32_t>(plant_->time() * 1e6);
    for (auto& b : buses_) {
      for (std::size_t i = 0; i < b.devices.driveCount(); ++i) {
        const auto j = static_cast<std::size_t>(b.joint[i]);
        b.devices.setJointState(i, readout_.joint_position[j], readout_.joint_velocity[j],
                                readout_.joint_torque[j]);
      }
      for (std::size_t i = 0; i < b.devices.sensorCount(); ++i) {
        if (b.devices.sensorConfig(i).type == canopen::SensorType::kImu) {
          b.devices.sensor(i).setImu(imu);
        } else if (b.contact[i] >= 0) {
          const auto& w = readout_.contact_wrench[static_cast<std::size_t>(b.contact[i])];
          canopen::FtSample ft;
          ft.force[0] = w.force.x, ft.force[1] = w.force.y, ft.force[2] = w.force.z;
          ft.torque[0] = w.torque.x, ft.torque[1] = w.torque.y, ft.torque[2] = w.torque.z;
          b.devices.sensor(i).setFt(ft);
        }
      }
    }
  }

  void apply(const FaultCommand& f) {
    auto& b = buses_[f.bus];
    const char* bus = plan_.buses[f.bus].name.c_str();
    switch (f.kind) {
      case FaultCommand::kBusOff:
      case FaultCommand::kBusOn: {
        can::HubControlMessage m;
        m.op = can::HubControlMessage::kSetBusOff;
        m.arg = f.kind == FaultCommand::kBusOff ? 1 : 0;
        b.hub->sendHubControl(m);
        std::fprintf(stderr, "drive_emulator: bus %s %s\n", bus, m.arg ? "OFF" : "on again");
        return;
      }
      default:
        break;
    }
    for (std::size_t i = 0; i < b.devices.driveCount(); ++i) {
      auto& d = b.devices.drive(i);
      if (d.nodeId() != f.node) continue;
      if (f.kind == FaultCommand::kDriveFault)
        d.injectFault(f.code);
      else
        d.setMuted(f.kind == FaultCommand::kHeartbeatStop);
    }
    for (std::size_t i = 0; i < b.devices.sensorCount(); ++i) {
      if (b.devices.sensorConfig(i).nodeId == f.node && f.kind != FaultCommand::kDriveFault) {
        b.devices.sensor(i).setMuted(f.kind == FaultCommand::kHeartbeatStop);
      }
    }
    static const char* kNames[] = {"drive fault", "heartbeat stop", "heartbeat resume"};
    std::fprintf(stderr, "drive_emulator: %s on bus %s node %d (code 0x%04X)\n", kNames[f.kind], bus, f.node,
                 f.code);
  }

  void applyScheduledFaults(double t) {
    for (auto& f : settings_.scheduled) {
      if (!f.done && t >= f.at_s) {
        f.done = true;
        apply(f);
      }
    }
  }

  void openControlSocket(const std::string& path) {
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.size() >= sizeof(addr.sun_path)) {
      std::cerr << "drive_emulator: control socket path too long, no control socket: " << path << "\n";
      return;
    }
    std::memcpy(addr.sun_path, path.c_str(), path.size());
    ctl_fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    ::unlink(path.c_str());
    if (ctl_fd_ < 0 || ::bind(ctl_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      throw std::runtime_error("drive_emulator: cannot bind control socket " + path + ": " +
                               std::strerror(errno));
    }
    ctl_path_ = path;
  }

  // Between steps; a command is rare, its parsing may allocate.
  void pollControlSocket() {
    if (ctl_fd_ < 0) return;
    char buf[256];
    ssize_t n;
    while ((n = ::recv(ctl_fd_, buf, sizeof buf - 1, 0)) > 0) {
      buf[n] = '\0';
      std::string text(buf);
      while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
      try {
        apply(parseFault(text, plan_));
      } catch (const std::exception& e) {
        std::cerr << "drive_emulator: control socket: " << e.what() << "\n";
      }
    }
  }

  void openRecording(const std::string& dir) {
    std::filesystem::create_directories(dir);
    std::vector<std::string> cols{"tick", "time"};
    sim::appendGroundTruthColumns(cols);
    for (auto j : kJointNames) cols.push_back("tau_applied_" + std::string(j));
    for (auto j : kJointNames) cols.push_back("tau_tick_" + std::string(j));
    row_.assign(cols.size(), 0.0);
    recorder_ = std::make_unique<recording::CsvRecorder>(dir + "/ground_truth.csv", cols);
  }

  // toro/ground_truth of the step just taken (tick = steps_ - 1, see the header comment), when something
  // reads it (the estimator in truth mode, a tool; ground_truth.csv records it in any case). Real-time
  // safe.
  void publishTruth() noexcept {
    if (!truth_writer_ || truth_writer_->matched() == 0) return;
    auto& h = truth_msg_.header();
    h.tick(steps_ - 1);
    h.time(static_cast<double>(steps_ - 1) * plant_->period());
    const std::int64_t stamp = monotonicNs();
    h.bridge_stamp_ns(stamp);
    h.source_stamp_ns(stamp);
    bridge::fillGroundTruth(truth_, truth_msg_);
    truth_writer_->write(truth_msg_);
  }

  void recordRow() noexcept {
    std::size_t i = 0;
    row_[i++] = static_cast<double>(steps_ - 1);
    row_[i++] = plant_->time();
    sim::writeGroundTruthRow(truth_, row_.data() + i);
    i += sim::kGroundTruthColumnCount;
    for (double t : tau_) row_[i++] = t;
    for (double t : tau_tick_) row_[i++] = t;
    recorder_->record(row_);
  }

  void refreshStatus() noexcept {
    plant_->readGroundTruth(truth_);
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "steps=%llu sim_time=%.3f base_z=%.4f send_failures=%llu late_syncs=%llu max_step_us=%.0f",
                  static_cast<unsigned long long>(steps_), plant_->time(), truth_.base_position.z,
                  static_cast<unsigned long long>(send_failures_),
                  static_cast<unsigned long long>(late_syncs_), max_step_ns_ * 1e-3);
    status_.assign(buf);
  }

  node::Runtime rt_;
  canopen::BusPlan plan_;
  Settings settings_;
  std::unique_ptr<sim::Plant> plant_;
  sim::SensorReadout readout_;
  sim::GroundTruthReadout truth_;
  std::vector<Bus> buses_;
  std::array<std::size_t, 16> held_count_{};
  std::vector<double> tau_, tau_tick_, row_;
  std::unique_ptr<recording::CsvRecorder> recorder_;
  std::unique_ptr<dds::Writer<msg::GroundTruth>> truth_writer_;
  msg::GroundTruth truth_msg_;
  int ctl_fd_ = -1;
  std::string ctl_path_, status_;
  std::uint64_t steps_ = 0, loops_ = 0, send_failures_ = 0, late_syncs_ = 0;
  std::int64_t max_step_ns_ = 0;
};

}  // namespace

int runDriveEmulator(const NodeOptions& o, canopen::BusPlan plan) {
  DriveEmulator emulator(o, std::move(plan));
  return emulator.run();
}

}  // namespace toro::hw_bridge
