#include "toro_canopen/master.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "toro/core/enum_table.hpp"
#include "toro_canopen/bus_planner.hpp"
#include "toro_canopen/sdo_client.hpp"

namespace toro::canopen {

using toro::can::CanStatus;
using toro::can::FrameFormat;
using toro::can::TxFrame;

const char* toString(MasterState s) noexcept {
  return core::enumEntry<MasterState::kFault>(
      s, {"unconfigured", "configured", "enabling", "running", "fault"}, "unknown");
}

const char* toString(CommandStatus s) noexcept {
  return core::enumEntry<CommandStatus::kNotStarted>(
      s,
      {"ok", "enabling", "safe state", "rejected: non-finite torque", "rejected: wrong vector size",
       "not started"},
      "unknown");
}

const char* describeFaults(uint32_t r, char* buf, std::size_t size) noexcept {
  static const char* const kNames[] = {"drive fault", "emergency",      "heartbeat loss", "PDO timeout",
                                       "bus-off",     "NMT state lost", "enable timeout", "send failed"};
  if (size == 0) return buf;
  buf[0] = '\0';
  std::size_t used = 0;
  for (int i = 0; i < 8; ++i) {
    if (!(r & (1u << i))) continue;
    const int w = std::snprintf(buf + used, size - used, "%s%s", used ? "|" : "", kNames[i]);
    if (w < 0 || static_cast<std::size_t>(w) >= size - used) break;
    used += static_cast<std::size_t>(w);
  }
  if (used == 0) std::snprintf(buf, size, "none");
  return buf;
}

CanopenMaster::CanopenMaster(const BusPlan& plan, std::vector<std::unique_ptr<toro::can::CanBus>> buses)
    : plan_(plan),
      hb_timeout_(std::chrono::milliseconds(plan.heartbeatTimeoutMs)),
      pdo_timeout_(std::chrono::milliseconds(plan.pdoTimeoutMs)),
      enable_timeout_(std::chrono::milliseconds(plan.enableTimeoutMs)) {
  checkBusLoad(plan);  // refuse a plan whose buses cannot hold the rate (throws BusConfigError)
  if (buses.size() != plan.buses.size())
    throw std::runtime_error(plan.sourceFile + ": CanopenMaster: " + std::to_string(buses.size()) +
                             " bus endpoints given for " + std::to_string(plan.buses.size()) +
                             " buses in the plan");
  for (std::size_t b = 0; b < buses.size(); ++b) {
    if (!buses[b])
      throw std::runtime_error(plan.sourceFile + ": CanopenMaster: bus endpoint " + std::to_string(b) +
                               " is null");
    Bus bus;
    bus.bus = std::move(buses[b]);
    bus.routeDrive.assign(0x800, -1);
    bus.routeSensor.assign(0x800, -1);
    const BusDescription& bd = plan.buses[b];
    for (const DriveConfig& d : bd.drives) {
      const auto j = static_cast<int16_t>(drives_.size());
      for (canid_t id : {tpdoCobId(1, d.nodeId), emcyCobId(d.nodeId), heartbeatCobId(d.nodeId)})
        bus.routeDrive[id] = j;
      drives_.push_back(Drive{d, b, DriveStatus{}});
      joint_names_.push_back(d.joint);
    }
    for (const SensorConfig& s : bd.sensors) {
      const auto k = static_cast<int16_t>(sensors_.size());
      for (canid_t id : {tpdoCobId(1, s.nodeId), emcyCobId(s.nodeId), heartbeatCobId(s.nodeId)})
        bus.routeSensor[id] = k;
      sensors_.push_back(Sensor{s, b, SensorStatus{}, ImuSample{}, FtSample{}});
    }
    bus.rxBudget = 8 * (bd.drives.size() + bd.sensors.size() + 4);
    bus.tx.resize(bd.drives.size() + 2);
    bus.txJoint.resize(bus.tx.size());
    bus.txStatus.resize(bus.tx.size());
    buses_.push_back(std::move(bus));
  }
  const std::size_t n = drives_.size();
  feedback_.position.assign(n, 0.0);
  feedback_.velocity.assign(n, 0.0);
  feedback_.torque.assign(n, 0.0);
  feedback_.fresh.assign(n, 0);
}

CanopenMaster::~CanopenMaster() {
  if (state_ == MasterState::kEnabling || state_ == MasterState::kRunning || state_ == MasterState::kFault)
    shutdown();
}

void CanopenMaster::configureBus(std::size_t b) {
  Bus& bus = buses_[b];
  const BusDescription& bd = plan_.buses[b];
  canfd_frame f;
  encodeNmt(NmtCommand::kEnterPreOperational, 0, f);
  if (bus.bus->send(f, FrameFormat::kClassic) != CanStatus::kOk)
    throw std::runtime_error("CAN bus '" + bd.name + "' (" + bd.interface +
                             "): cannot send NMT pre-operational");
  SdoClient sdo(*bus.bus, std::chrono::milliseconds(plan_.sdoTimeoutMs), plan_.sdoRetries);
  sdo.setOtherFrameSink([this, b](const toro::can::RxFrame& rx) { handleFrame(b, rx, Clock::now()); });
  sdo.setRetryNotice([&](uint8_t node, uint16_t idx, uint8_t sub, int attempt, int of) {
    const char* kind = "node";
    const char* name = "?";
    for (const DriveConfig& d : bd.drives)
      if (d.nodeId == node) kind = "joint", name = d.joint.c_str();
    for (const SensorConfig& s : bd.sensors)
      if (s.nodeId == node) kind = "sensor", name = s.name.c_str();
    std::fprintf(stderr,
                 "CAN bus '%s' (%s) %s '%s' (node %u): no SDO answer for 0x%04X:%02X within %u ms, "
                 "attempt %d of %d\n",
                 bd.name.c_str(), bd.interface.c_str(), kind, name, node, idx, sub, plan_.sdoTimeoutMs,
                 attempt, of);
  });
  auto check = [&](const SdoResult& r, const std::string& who, uint8_t node, uint16_t idx, uint8_t sub,
                   const char* what) {
    if (!r.ok())
      throw std::runtime_error("CAN bus '" + bd.name + "' " + who + ": " + what + ": " +
                               r.describe(node, idx, sub));
  };
  auto dl = [&](const std::string& who, uint8_t node, uint16_t idx, uint8_t sub, uint32_t v, uint8_t size,
                const char* what) {
    check(sdo.download(node, idx, sub, v, size), who, node, idx, sub, what);
  };
  const uint32_t hbConsumer =
      plan_.driveConsumerTimeoutMs == 0
          ? 0u
          : (static_cast<uint32_t>(plan_.masterNodeId) << 16) | plan_.driveConsumerTimeoutMs;
  for (const DriveConfig& d : bd.drives) {
    const std::string who = "joint '" + d.joint + "' (node " + std::to_string(d.nodeId) + ")";
    const uint8_t n = d.nodeId;
    uint32_t deviceType = 0;
    check(sdo.uploadU32(n, 0x1000, 0, deviceType), who, n, 0x1000, 0, "reading device type");
    if ((deviceType & 0xFFFF) != 402) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "0x%08X", deviceType);
      throw std::runtime_error("CAN bus '" + bd.name + "' " + who + ": device type 0x1000 = " + buf +
                               " is not a CiA 402 drive (low word must be 402 = 0x0192)");
    }
    dl(who, n, 0x6060, 0, 10, 1, "setting mode of operation to cyclic synchronous torque (10)");
    // RPDO1: invalidate, clear mapping, map, count, transmission type 1 (synchronous), validate.
    dl(who, n, 0x1400, 1, 0x80000000u | rpdoCobId(1, n), 4, "disabling RPDO1");
    dl(who, n, 0x1600, 0, 0, 1, "clearing RPDO1 mapping");
    dl(who, n, 0x1600, 1, kMapControlword, 4, "mapping controlword to RPDO1");
    dl(who, n, 0x1600, 2, kMapTargetTorque, 4, "mapping target torque to RPDO1");
    dl(who, n, 0x1600, 0, 2, 1, "enabling RPDO1 mapping");
    dl(who, n, 0x1400, 2, 1, 1, "setting RPDO1 synchronous");
    dl(who, n, 0x1400, 1, rpdoCobId(1, n), 4, "enabling RPDO1");
    dl(who, n, 0x1800, 1, 0x80000000u | tpdoCobId(1, n), 4, "disabling TPDO1");
    dl(who, n, 0x1A00, 0, 0, 1, "clearing TPDO1 mapping");
    dl(who, n, 0x1A00, 1, kMapStatusword, 4, "mapping statusword to TPDO1");
    dl(who, n, 0x1A00, 2, kMapPositionActual, 4, "mapping position actual to TPDO1");
    dl(who, n, 0x1A00, 3, kMapVelocityActual, 4, "mapping velocity actual to TPDO1");
    dl(who, n, 0x1A00, 4, kMapTorqueActual, 4, "mapping torque actual to TPDO1");
    dl(who, n, 0x1A00, 0, 4, 1, "enabling TPDO1 mapping");
    dl(who, n, 0x1800, 2, 1, 1, "setting TPDO1 to every SYNC");
    dl(who, n, 0x1800, 1, tpdoCobId(1, n), 4, "enabling TPDO1");
    const double maxPermille = std::ceil(d.torqueLimitNm / d.scaling.ratedTorqueNm * 1000.0);
    dl(who, n, 0x6072, 0, static_cast<uint32_t>(maxPermille), 2, "setting max torque");
    dl(who, n, 0x1017, 0, plan_.driveHeartbeatMs, 2, "setting heartbeat producer time");
    dl(who, n, 0x1016, 1, hbConsumer, 4, "setting heartbeat consumer of the master");
  }
  for (const SensorConfig& s : bd.sensors) {
    const std::string who = "sensor '" + s.name + "' (node " + std::to_string(s.nodeId) + ")";
    dl(who, s.nodeId, 0x1017, 0, plan_.driveHeartbeatMs, 2, "setting heartbeat producer time");
  }
}

void CanopenMaster::configure() {
  for (std::size_t b = 0; b < buses_.size(); ++b) configureBus(b);
  state_ = MasterState::kConfigured;
}

void CanopenMaster::start(Clock::time_point now) noexcept {
  canfd_frame f;
  encodeNmt(NmtCommand::kStart, 0, f);
  for (Bus& b : buses_) b.bus->send(f, FrameFormat::kClassic);
  // Grace: supervision starts counting from now.
  for (Drive& d : drives_) {
    d.status.lastHeartbeat = now;
    d.status.lastTpdo = now;
    d.status.faults = 0;
  }
  for (Sensor& s : sensors_) {
    s.status.lastHeartbeat = now;
    s.status.lastPdo = now;
    s.status.faults = 0;
  }
  for (Bus& b : buses_) b.faults = 0;
  beginStartHandshake(now);
  faults_ = 0;
  first_fault_ = FaultRecord{};
  enable_start_ = now;
  last_master_heartbeat_ = now - std::chrono::milliseconds(plan_.masterHeartbeatMs);
  state_ = MasterState::kEnabling;
}

void CanopenMaster::beginStartHandshake(Clock::time_point now) noexcept {
  for (Drive& d : drives_) {
    d.status.operationalSeen = false;
    d.start = StartHandshake{now, 0};
  }
  for (Sensor& s : sensors_) {
    s.status.operationalSeen = false;
    s.start = StartHandshake{now, 0};
  }
}

bool CanopenMaster::nmtStateIsFault(NmtState s, bool operational_seen, const StartHandshake& h,
                                    Clock::time_point now) noexcept {
  if (s == NmtState::kOperational) return false;
  // Produced before the device saw the NMT start: superviseStart() decides when that is too long.
  if (s == NmtState::kPreOperational && !operational_seen &&
      (now - h.since <= hb_timeout_ || h.resends < kNmtStartResends)) {
    ++stale_heartbeats_;
    return false;
  }
  return true;
}

bool CanopenMaster::superviseStart(std::size_t bus, uint8_t node, NmtState nmt, bool operational_seen,
                                   bool heartbeat_seen, StartHandshake& h, Clock::time_point now) noexcept {
  if (operational_seen || now - h.since <= hb_timeout_) return false;
  if (h.resends >= kNmtStartResends) return true;
  // Silent since the start: heartbeat supervision latches it; otherwise the NMT start was lost.
  if (!heartbeat_seen || nmt != NmtState::kPreOperational) return false;
  canfd_frame f;
  encodeNmt(NmtCommand::kStart, node, f);
  buses_[bus].bus->send(f, FrameFormat::kClassic);
  h.since = now;
  ++h.resends;
  ++nmt_start_resends_;
  return false;
}

void CanopenMaster::latch(uint32_t reasons, int bus, int joint, int sensor, Clock::time_point now) noexcept {
  if (state_ != MasterState::kEnabling && state_ != MasterState::kRunning && state_ != MasterState::kFault)
    return;
  if (joint >= 0) drives_[static_cast<std::size_t>(joint)].status.faults |= reasons;
  if (sensor >= 0) sensors_[static_cast<std::size_t>(sensor)].status.faults |= reasons;
  if (bus >= 0 && joint < 0 && sensor < 0) buses_[static_cast<std::size_t>(bus)].faults |= reasons;
  if (first_fault_.reasons == 0) first_fault_ = FaultRecord{reasons, bus, joint, sensor, now};
  faults_ |= reasons;
  state_ = MasterState::kFault;
}

void CanopenMaster::handleFrame(std::size_t b, const toro::can::RxFrame& rx, Clock::time_point now) noexcept {
  if (rx.isError() || (rx.frame.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG))) return;
  const canid_t id = rx.id();
  if (id >= 0x800) return;
  const Bus& bus = buses_[b];
  const bool supervising = state_ == MasterState::kEnabling || state_ == MasterState::kRunning;
  if (const int16_t j = bus.routeDrive[id]; j >= 0) {
    Drive& d = drives_[static_cast<std::size_t>(j)];
    DriveStatus& st = d.status;
    if (id == tpdoCobId(1, d.cfg.nodeId)) {
      DriveTpdo t;
      if (!decodeTpdo(rx.frame, t)) {
        ++st.badFrames;
        return;
      }
      st.statusword = t.statusword;
      st.power = decodeStatusword(t.statusword);
      st.lastTpdo = now;
      st.operationalSeen = true;  // TPDOs flow only in NMT operational
      ++st.tpdoCount;
      const std::size_t k = static_cast<std::size_t>(j);
      feedback_.position[k] = d.cfg.scaling.positionRad(t.position);
      feedback_.velocity[k] = d.cfg.scaling.velocityRadS(t.velocity);
      feedback_.torque[k] = d.cfg.scaling.torqueNm(t.torque);
      feedback_.fresh[k] = 1;
    } else if (id == emcyCobId(d.cfg.nodeId)) {
      Emergency e;
      if (!decodeEmergency(rx.frame, e)) {
        ++st.badFrames;
        return;
      }
      st.lastEmergencyCode = e.errorCode;
      if (e.errorCode != 0 && supervising) latch(kFaultEmergency, static_cast<int>(b), j, -1, now);
    } else {
      uint8_t node;
      NmtState s;
      if (!decodeHeartbeat(rx.frame, node, s)) {
        ++st.badFrames;
        return;
      }
      st.nmt = s;
      st.heartbeatSeen = true;
      st.lastHeartbeat = now;
      if (supervising && nmtStateIsFault(s, st.operationalSeen, d.start, now))
        latch(kFaultNmtState, static_cast<int>(b), j, -1, now);
      if (s == NmtState::kOperational && !st.operationalSeen) {
        st.operationalSeen = true;
        st.lastTpdo = now;  // PDO supervision starts when the device is operational
      }
    }
    return;
  }
  if (const int16_t k = bus.routeSensor[id]; k >= 0) {
    Sensor& s = sensors_[static_cast<std::size_t>(k)];
    if (id == tpdoCobId(1, s.cfg.nodeId)) {
      const SensorDecodeStatus ds =
          s.cfg.type == SensorType::kImu ? decodeImu(rx.frame, s.imu) : decodeFt(rx.frame, s.ft);
      if (ds != SensorDecodeStatus::kOk) {
        ++s.status.badFrames;
        return;
      }
      s.status.lastPdo = now;
      s.status.operationalSeen = true;
      ++s.status.pdoCount;
    } else if (id == heartbeatCobId(s.cfg.nodeId)) {
      uint8_t node;
      NmtState st;
      if (decodeHeartbeat(rx.frame, node, st)) {
        s.status.lastHeartbeat = now;
        s.status.nmt = st;
        s.status.heartbeatSeen = true;
        if (supervising && nmtStateIsFault(st, s.status.operationalSeen, s.start, now))
          latch(kFaultNmtState, static_cast<int>(b), -1, k, now);
        if (st == NmtState::kOperational && !s.status.operationalSeen) {
          s.status.operationalSeen = true;
          s.status.lastPdo = now;
        }
      } else {
        ++s.status.badFrames;
      }
    } else {
      Emergency e;
      if (decodeEmergency(rx.frame, e) && e.errorCode != 0 && supervising)
        latch(kFaultEmergency, static_cast<int>(b), -1, k, now);
    }
  }
}

void CanopenMaster::poll(Clock::time_point now) noexcept {
  if (state_ == MasterState::kUnconfigured) return;
  for (uint8_t& f : feedback_.fresh) f = 0;
  toro::can::RxFrame rx;
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    Bus& bus = buses_[b];
    for (std::size_t k = 0; k < bus.rxBudget; ++k) {
      if (bus.bus->receive(rx, std::chrono::nanoseconds{0}) != CanStatus::kOk) break;
      handleFrame(b, rx, now);
    }
    const toro::can::BusState s = bus.bus->state();
    if (s == toro::can::BusState::kBusOff || s == toro::can::BusState::kRestarted)
      latch(kFaultBusOff, static_cast<int>(b), -1, -1, now);
  }
  supervise(now);
}

void CanopenMaster::supervise(Clock::time_point now) noexcept {
  if (state_ != MasterState::kEnabling && state_ != MasterState::kRunning && state_ != MasterState::kFault)
    return;
  const bool handshake = state_ != MasterState::kFault;
  bool allEnabled = true;
  for (std::size_t j = 0; j < drives_.size(); ++j) {
    Drive& d = drives_[j];
    DriveStatus& st = d.status;
    const int b = static_cast<int>(d.bus);
    if (now - st.lastHeartbeat > hb_timeout_) latch(kFaultHeartbeatLoss, b, static_cast<int>(j), -1, now);
    if (handshake &&
        superviseStart(d.bus, d.cfg.nodeId, st.nmt, st.operationalSeen, st.heartbeatSeen, d.start, now))
      latch(kFaultNmtState, b, static_cast<int>(j), -1, now);
    // PDOs flow only in NMT operational: until the device reported it, the start handshake (and the
    // enable timeout) supervise it instead.
    if (st.operationalSeen && now - st.lastTpdo > pdo_timeout_)
      latch(kFaultPdoTimeout, b, static_cast<int>(j), -1, now);
    const bool faulted = st.power == PowerState::kFault || st.power == PowerState::kFaultReactionActive;
    // While enabling, a drive still in Fault is being reset; once running any drop-out is a fault.
    // In Fault only real drive faults are added (safe-state outputs may disable healthy drives).
    if ((state_ == MasterState::kRunning && (faulted || st.power != PowerState::kOperationEnabled)) ||
        (state_ == MasterState::kFault && faulted))
      latch(kFaultDrive, b, static_cast<int>(j), -1, now);
    allEnabled = allEnabled && st.power == PowerState::kOperationEnabled;
  }
  for (std::size_t k = 0; k < sensors_.size(); ++k) {
    Sensor& sn = sensors_[k];
    SensorStatus& st = sn.status;
    const int b = static_cast<int>(sn.bus);
    if (now - st.lastHeartbeat > hb_timeout_) latch(kFaultHeartbeatLoss, b, -1, static_cast<int>(k), now);
    if (handshake &&
        superviseStart(sn.bus, sn.cfg.nodeId, st.nmt, st.operationalSeen, st.heartbeatSeen, sn.start, now))
      latch(kFaultNmtState, b, -1, static_cast<int>(k), now);
    if (st.operationalSeen && now - st.lastPdo > pdo_timeout_)
      latch(kFaultPdoTimeout, b, -1, static_cast<int>(k), now);
  }
  if (state_ == MasterState::kEnabling) {
    if (allEnabled)
      state_ = MasterState::kRunning;
    else if (now - enable_start_ > enable_timeout_)
      latch(kFaultEnableTimeout, -1, -1, -1, now);
  }
}

CommandStatus CanopenMaster::command(std::span<const double> tau, Clock::time_point now) noexcept {
  if (state_ == MasterState::kUnconfigured || state_ == MasterState::kConfigured)
    return CommandStatus::kNotStarted;
  CommandStatus status = CommandStatus::kOk;
  if (tau.size() != drives_.size()) {
    status = CommandStatus::kRejectedSize;
  } else {
    for (double t : tau)
      if (!std::isfinite(t)) {
        status = CommandStatus::kRejectedNonFinite;
        break;
      }
  }
  if (status != CommandStatus::kOk) ++rejected_commands_;
  if (status == CommandStatus::kOk && state_ == MasterState::kEnabling) status = CommandStatus::kEnabling;
  if (status == CommandStatus::kOk && state_ == MasterState::kFault) status = CommandStatus::kSafeState;
  sendAll(now, status == CommandStatus::kOk, tau);
  return status;
}

CommandStatus CanopenMaster::commandSafeState(Clock::time_point now) noexcept {
  if (state_ == MasterState::kUnconfigured || state_ == MasterState::kConfigured)
    return CommandStatus::kNotStarted;
  sendAll(now, false, {});
  return state_ == MasterState::kEnabling ? CommandStatus::kEnabling : CommandStatus::kSafeState;
}

void CanopenMaster::sendAll(Clock::time_point now, bool use_tau, std::span<const double> tau) noexcept {
  const bool enabling = state_ == MasterState::kEnabling;
  for (std::size_t j = 0; j < drives_.size(); ++j) {
    Drive& d = drives_[j];
    DriveStatus& st = d.status;
    DriveRpdo p;
    if (use_tau) {
      double t = tau[j];
      const double lim = d.cfg.torqueLimitNm;
      if (t > lim || t < -lim) {
        t = t > lim ? lim : -lim;
        ++clamped_commands_;
      }
      p.controlword = cw::kEnableOperationCmd;
      p.targetTorque = d.cfg.scaling.torquePermille(t);
    } else if (enabling) {
      p.controlword = controlwordTowardEnabled(st.power, st.lastControlword);
      p.targetTorque = 0;
    } else if (plan_.safeState == SafeStateMode::kQuickStop && state_ == MasterState::kFault) {
      p.controlword = cw::kQuickStopCmd;
      p.targetTorque = 0;
    } else if (plan_.safeState == SafeStateMode::kQuickStop && st.power == PowerState::kOperationEnabled) {
      p.controlword = cw::kEnableOperationCmd;  // no fault: hold zero torque, stay enabled
      p.targetTorque = 0;
    } else if (st.power == PowerState::kOperationEnabled) {
      // Damping -kd * dq from the latest velocity; zero when that velocity is stale.
      double t = 0.0;
      if (now - st.lastTpdo <= pdo_timeout_) t = -d.cfg.dampingNmsPerRad * feedback_.velocity[j];
      const double lim = d.cfg.torqueLimitNm;
      t = t > lim ? lim : (t < -lim ? -lim : t);
      p.controlword = cw::kEnableOperationCmd;
      p.targetTorque = d.cfg.scaling.torquePermille(t);
    } else {
      p.controlword = cw::kDisableVoltage;  // never (re-)enable a drive while faulted
      p.targetTorque = 0;
    }
    Bus& bus = buses_[d.bus];
    TxFrame& out = bus.tx[bus.txCount];
    encodeRpdo(d.cfg.nodeId, p, FrameFormat::kFd, out.frame);
    out.format = FrameFormat::kFd;
    bus.txJoint[bus.txCount++] = static_cast<int>(j);
    st.lastControlword = p.controlword;
    st.lastTargetPermille = p.targetTorque;
  }
  const bool hbDue = now - last_master_heartbeat_ >= std::chrono::milliseconds(plan_.masterHeartbeatMs);
  if (hbDue) last_master_heartbeat_ = now;
  // Per bus, in this order: its RPDOs, SYNC, the master heartbeat when due, with one sendBatch (one
  // system call on the user-space bus instead of one per frame). A refused frame latches as its own
  // send() did: bus-off, or a send failure naming the drive (the SYNC: the bus); the heartbeat none.
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    Bus& bus = buses_[b];
    encodeSync(bus.tx[bus.txCount].frame);
    bus.tx[bus.txCount].format = FrameFormat::kClassic;
    bus.txJoint[bus.txCount++] = -1;
    if (hbDue) {
      encodeHeartbeat(plan_.masterNodeId, NmtState::kOperational, bus.tx[bus.txCount].frame);
      bus.tx[bus.txCount].format = FrameFormat::kClassic;
      bus.txJoint[bus.txCount++] = -2;
    }
    bus.bus->sendBatch(bus.tx.data(), bus.txCount, bus.txStatus.data());
    for (std::size_t k = 0; k < bus.txCount; ++k) {
      const CanStatus s = bus.txStatus[k];
      if (s == CanStatus::kOk || bus.txJoint[k] == -2) continue;
      if (s == CanStatus::kBusOff)
        latch(kFaultBusOff, static_cast<int>(b), -1, -1, now);
      else
        latch(kFaultSendFailed, static_cast<int>(b), bus.txJoint[k], -1, now);
    }
    bus.txCount = 0;
  }
}

bool CanopenMaster::rearm(Clock::time_point now) noexcept {
  if (state_ == MasterState::kRunning || state_ == MasterState::kEnabling) return true;
  if (state_ != MasterState::kFault) return false;
  for (const Bus& b : buses_)
    if (b.bus->state() == toro::can::BusState::kBusOff) return false;
  // Every device must be alive (fresh heartbeat). PDOs cannot be checked before NMT start is
  // re-sent, so they get a fresh grace period and Enabling supervises them again.
  for (const Drive& d : drives_)
    if (now - d.status.lastHeartbeat > hb_timeout_) return false;
  for (const Sensor& s : sensors_)
    if (now - s.status.lastHeartbeat > hb_timeout_) return false;
  canfd_frame f;
  encodeNmt(NmtCommand::kStart, 0, f);
  for (Bus& b : buses_) {
    b.bus->acknowledgeRestart();
    b.faults = 0;
    b.bus->send(f, FrameFormat::kClassic);
  }
  for (Drive& d : drives_) {
    d.status.faults = 0;
    d.status.lastTpdo = now;
  }
  for (Sensor& s : sensors_) {
    s.status.faults = 0;
    s.status.lastPdo = now;
  }
  beginStartHandshake(now);
  faults_ = 0;
  first_fault_ = FaultRecord{};
  enable_start_ = now;
  state_ = MasterState::kEnabling;
  return true;
}

void CanopenMaster::shutdown() noexcept {
  canfd_frame f;
  for (Drive& d : drives_) {
    encodeRpdo(d.cfg.nodeId, DriveRpdo{cw::kDisableVoltage, 0}, FrameFormat::kFd, f);
    buses_[d.bus].bus->send(f, FrameFormat::kFd);
    d.status.lastControlword = cw::kDisableVoltage;
  }
  for (Bus& b : buses_) {
    encodeSync(f);
    b.bus->send(f, FrameFormat::kClassic);
    encodeNmt(NmtCommand::kEnterPreOperational, 0, f);
    b.bus->send(f, FrameFormat::kClassic);
  }
  state_ = MasterState::kConfigured;
}

std::chrono::nanoseconds CanopenMaster::heartbeatAge(std::size_t j, Clock::time_point now) const noexcept {
  return now - drives_[j].status.lastHeartbeat;
}
std::chrono::nanoseconds CanopenMaster::pdoAge(std::size_t j, Clock::time_point now) const noexcept {
  return now - drives_[j].status.lastTpdo;
}

}  // namespace toro::canopen
