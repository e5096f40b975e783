#include "toro_canopen/bus_config.hpp"

#include <set>

#include "toro_canopen/cia301.hpp"

namespace toro::canopen {

namespace {

using core::Param;
using core::Range;

constexpr double kTwoPi = 6.283185307179586476925286766559;

// Every bus file message reads "<file>: <key>: <problem> (line N)" (see bus_config.hpp).
Param load(const std::string& path) {
  return core::loadParams(path, "bus file", core::MessageStyle::kBusFile);
}

int sign(const Param& p) {
  const auto s = static_cast<int>(p.integer(-1, 1));
  if (s == 0) p.fail("must be +1 or -1");
  return s;
}

struct DriveDefaults {
  double countsPerRev = 524288;
  long long zeroCounts = 0;
  int sign = 1;
  double dampingNmsPerRad = 0;
  double ratedFraction = 0.5;  // rated torque as a fraction of the limit when rated_torque_nm is absent
};

DriveDefaults parseDefaults(const Param& n) {
  DriveDefaults d;
  if (!n) return d;
  n.allowOnly({"counts_per_rev", "zero_counts", "sign", "damping_nms_per_rad", "rated_fraction_of_limit"});
  d.countsPerRev = n.find("counts_per_rev").numberOr(d.countsPerRev, Range::closed(1, 1e12));
  d.zeroCounts = n.find("zero_counts").integerOr(d.zeroCounts, INT32_MIN, INT32_MAX);
  if (const Param s = n.find("sign")) d.sign = sign(s);
  d.dampingNmsPerRad = n.find("damping_nms_per_rad").numberOr(d.dampingNmsPerRad, Range::closed(0, 1e4));
  d.ratedFraction = n.find("rated_fraction_of_limit").numberOr(d.ratedFraction, Range::closed(1e-3, 1));
  return d;
}

DriveConfig parseDrive(const Param& n, const DriveDefaults& d) {
  n.allowOnly({"joint", "node_id", "torque_limit_nm", "rated_torque_nm", "counts_per_rev", "zero_counts",
               "sign", "damping_nms_per_rad"});
  DriveConfig dc;
  dc.joint = n.at("joint").nonEmptyText();
  dc.nodeId = static_cast<uint8_t>(n.at("node_id").integer(1, 127));
  const Param limit = n.at("torque_limit_nm");
  dc.torqueLimitNm = limit.number(Range::closed(1e-6, 1e5));
  dc.scaling.ratedTorqueNm =
      n.find("rated_torque_nm").numberOr(dc.torqueLimitNm * d.ratedFraction, Range::closed(1e-6, 1e5));
  // The limit must be representable in the int16 per-mille target torque.
  if (dc.torqueLimitNm / dc.scaling.ratedTorqueNm * 1000.0 > 32767.0)
    limit.fail("limit exceeds 32.767 x rated torque (int16 per mille range)");
  const double cpr = n.find("counts_per_rev").numberOr(d.countsPerRev, Range::closed(1, 1e12));
  dc.scaling.countsPerRad = cpr / kTwoPi;
  dc.scaling.zeroCounts =
      static_cast<int32_t>(n.find("zero_counts").integerOr(d.zeroCounts, INT32_MIN, INT32_MAX));
  dc.scaling.sign = d.sign;
  if (const Param s = n.find("sign")) dc.scaling.sign = sign(s);
  dc.dampingNmsPerRad = n.find("damping_nms_per_rad").numberOr(d.dampingNmsPerRad, Range::closed(0, 1e4));
  return dc;
}

BusPlan parsePlan(const Param& root) {
  root.allowOnly({"rate_hz", "load_limit", "transport", "run_dir", "userspace_quantum_us", "master_node_id",
                  "timing", "safe_state", "drive_defaults", "buses"});
  BusPlan p;
  p.sourceFile = root.file();
  p.rateHz = root.find("rate_hz").numberOr(p.rateHz, Range::closed(1, 10000));
  p.loadLimit = root.find("load_limit").numberOr(p.loadLimit, Range::closed(0.01, 1.0));
  if (const Param t = root.find("transport")) {
    p.transport =
        t.choice<toro::can::BusConfig::Kind>({{"socketcan", toro::can::BusConfig::Kind::kSocketCan},
                                              {"userspace", toro::can::BusConfig::Kind::kUserSpace}});
  }
  if (const Param r = root.find("run_dir"); r && !r.isNull()) p.runDir = r.text();
  p.userspaceQuantumUs =
      static_cast<uint32_t>(root.find("userspace_quantum_us").integerOr(p.userspaceQuantumUs, 0, 1000));
  p.masterNodeId = static_cast<uint8_t>(root.find("master_node_id").integerOr(p.masterNodeId, 1, 127));
  const Param t = root.find("timing");
  if (t) {
    t.allowOnly({"drive_heartbeat_ms", "master_heartbeat_ms", "drive_consumer_timeout_ms",
                 "heartbeat_timeout_ms", "pdo_timeout_ms", "sdo_timeout_ms", "sdo_retries",
                 "enable_timeout_ms", "feedback_wait_us"});
  }
  auto ms = [&](const char* k, auto& dst, long long lo, long long hi) {
    dst = static_cast<std::remove_reference_t<decltype(dst)>>(t.find(k).integerOr(dst, lo, hi));
  };
  ms("drive_heartbeat_ms", p.driveHeartbeatMs, 1, 65535);
  ms("master_heartbeat_ms", p.masterHeartbeatMs, 1, 65535);
  ms("drive_consumer_timeout_ms", p.driveConsumerTimeoutMs, 0, 65535);
  ms("heartbeat_timeout_ms", p.heartbeatTimeoutMs, 1, 600000);
  ms("pdo_timeout_ms", p.pdoTimeoutMs, 1, 600000);
  ms("sdo_timeout_ms", p.sdoTimeoutMs, 1, 600000);
  ms("sdo_retries", p.sdoRetries, 0, 10);
  ms("enable_timeout_ms", p.enableTimeoutMs, 1, 600000);
  ms("feedback_wait_us", p.feedbackWaitUs, 0, 100000);
  if (p.heartbeatTimeoutMs <= p.driveHeartbeatMs)
    t.find("heartbeat_timeout_ms")
        .fail("must be longer than timing.drive_heartbeat_ms (" + std::to_string(p.driveHeartbeatMs) + ")");
  if (p.driveConsumerTimeoutMs != 0 && p.driveConsumerTimeoutMs <= p.masterHeartbeatMs)
    t.find("drive_consumer_timeout_ms")
        .fail("must be longer than timing.master_heartbeat_ms (" + std::to_string(p.masterHeartbeatMs) +
              ") or 0");
  if (p.pdoTimeoutMs * p.rateHz / 1000.0 < 1.0)
    t.find("pdo_timeout_ms").fail("shorter than one cycle at rate_hz");
  if (const Param s = root.find("safe_state")) {
    p.safeState = s.choice<SafeStateMode>(
        {{"damping", SafeStateMode::kDamping}, {"quick_stop", SafeStateMode::kQuickStop}});
  }
  const DriveDefaults defaults = parseDefaults(root.find("drive_defaults"));
  const Param buses = root.at("buses");
  if (!buses.isList() || buses.items().empty()) buses.fail("must be a non-empty list");
  std::set<std::string> joints, busNames, interfaces;
  for (const Param& b : buses.items()) {
    b.allowOnly({"name", "interface", "nominal_bitrate", "data_bitrate", "drives", "sensors"});
    BusDescription bd;
    bd.name = b.at("name").nonEmptyText();
    bd.interface = b.at("interface").nonEmptyText();
    if (!busNames.insert(bd.name).second) b.at("name").fail("duplicate bus name '" + bd.name + "'");
    if (!interfaces.insert(bd.interface).second)
      b.at("interface").fail("interface '" + bd.interface + "' used twice");
    bd.nominalBitrate =
        static_cast<uint32_t>(b.find("nominal_bitrate").integerOr(bd.nominalBitrate, 10000, 1000000));
    bd.dataBitrate = static_cast<uint32_t>(b.find("data_bitrate").integerOr(bd.dataBitrate, 10000, 12000000));
    if (bd.dataBitrate < bd.nominalBitrate)
      b.find("data_bitrate").fail("must be >= nominal_bitrate (" + std::to_string(bd.nominalBitrate) + ")");
    std::set<unsigned> nodes;
    if (const Param ds = b.find("drives")) {
      for (const Param& item : ds.items()) {
        DriveConfig dc = parseDrive(item, defaults);
        if (!joints.insert(dc.joint).second) item.at("joint").fail("joint '" + dc.joint + "' appears twice");
        if (dc.nodeId == p.masterNodeId) item.at("node_id").fail("equals master_node_id");
        if (!nodes.insert(dc.nodeId).second)
          item.at("node_id").fail("node id " + std::to_string(dc.nodeId) + " used twice on bus '" + bd.name +
                                  "'");
        bd.drives.push_back(std::move(dc));
      }
    }
    if (const Param ss = b.find("sensors")) {
      for (const Param& item : ss.items()) {
        item.allowOnly({"name", "type", "node_id"});
        SensorConfig sc;
        sc.name = item.at("name").nonEmptyText();
        sc.type =
            item.at("type").choice<SensorType>({{"imu", SensorType::kImu}, {"ft", SensorType::kForceTorque}});
        sc.nodeId = static_cast<uint8_t>(item.at("node_id").integer(1, 127));
        if (sc.nodeId == p.masterNodeId) item.at("node_id").fail("equals master_node_id");
        if (!nodes.insert(sc.nodeId).second)
          item.at("node_id").fail("node id " + std::to_string(sc.nodeId) + " used twice on bus '" + bd.name +
                                  "'");
        bd.sensors.push_back(std::move(sc));
      }
    }
    if (bd.drives.empty() && bd.sensors.empty()) b.fail("bus has neither drives nor sensors");
    p.buses.push_back(std::move(bd));
  }
  return p;
}

}  // namespace

std::size_t BusPlan::jointCount() const {
  std::size_t n = 0;
  for (const auto& b : buses) n += b.drives.size();
  return n;
}

std::vector<std::string> BusPlan::jointNames() const {
  std::vector<std::string> out;
  for (const auto& b : buses)
    for (const auto& d : b.drives) out.push_back(d.joint);
  return out;
}

BusPlan parseBusPlan(const std::string& text, const std::string& source) {
  return parsePlan(core::parseParams(text, source, core::MessageStyle::kBusFile));
}

BusPlan loadBusPlan(const std::string& path) {
  return parsePlan(load(path));
}

void checkJointCoverage(const BusPlan& plan, const std::vector<std::string>& expected) {
  const auto names = plan.jointNames();
  const std::set<std::string> have(names.begin(), names.end()), want(expected.begin(), expected.end());
  std::string missing, unknown;
  for (const auto& n : want)
    if (!have.count(n)) missing += (missing.empty() ? "" : ", ") + n;
  for (const auto& n : have)
    if (!want.count(n)) unknown += (unknown.empty() ? "" : ", ") + n;
  if (!missing.empty() || !unknown.empty())
    throw BusConfigError(plan.sourceFile + ": buses: joint coverage: " +
                         (missing.empty() ? "" : "missing joints [" + missing + "] ") +
                         (unknown.empty() ? "" : "joints not in the robot [" + unknown + "]"));
}

toro::can::BusConfig makeBusConfig(const BusPlan& plan, std::size_t i) {
  const BusDescription& b = plan.buses.at(i);
  toro::can::BusConfig c;
  c.kind = plan.transport;
  c.name = b.interface;
  c.nominalBitrate = b.nominalBitrate;
  c.dataBitrate = b.dataBitrate;
  c.runDir = plan.runDir;
  c.deliveryQuantum = std::chrono::microseconds(plan.userspaceQuantumUs);
  return c;
}

}  // namespace toro::canopen
