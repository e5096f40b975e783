#include "toro_canopen/bus_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "toro_canopen/cia301.hpp"

namespace toro::canopen {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

struct Ctx {
  std::string file;
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw BusConfigError(file + ": " + key + ": " + problem);
  }
};

void checkKeys(const Ctx& c, const YAML::Node& n, const std::string& where,
               const std::set<std::string>& allowed) {
  if (!n.IsMap()) c.fail(where.empty() ? "<top level>" : where, "must be a mapping");
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      c.fail(where.empty() ? k : where + "." + k, "unknown key (allowed: " + list + ")");
    }
  }
}

double getDouble(const Ctx& c, const YAML::Node& n, const std::string& key, double lo, double hi) {
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    c.fail(key, "'" + (n.IsScalar() ? n.Scalar() : std::string("<non-scalar>")) + "' is not a number");
  }
  if (!std::isfinite(v)) c.fail(key, "must be finite");
  if (v < lo || v > hi) {
    std::ostringstream os;
    os << v << " is out of range [" << lo << ", " << hi << "]";
    c.fail(key, os.str());
  }
  return v;
}

long long getInt(const Ctx& c, const YAML::Node& n, const std::string& key, long long lo, long long hi) {
  long long v = 0;
  try {
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    c.fail(key, "'" + (n.IsScalar() ? n.Scalar() : std::string("<non-scalar>")) + "' is not an integer");
  }
  if (v < lo || v > hi)
    c.fail(key,
           std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

std::string getString(const Ctx& c, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) c.fail(key, "must be a string");
  const std::string s = n.as<std::string>();
  if (s.empty()) c.fail(key, "must not be empty");
  return s;
}

const YAML::Node require(const Ctx& c, const YAML::Node& parent, const char* k, const std::string& where) {
  const YAML::Node n = parent[k];
  if (!n) c.fail(where.empty() ? k : where + "." + k, "missing required key");
  return n;
}

struct DriveDefaults {
  double countsPerRev = 524288;
  long long zeroCounts = 0;
  int sign = 1;
  double dampingNmsPerRad = 0;
  double ratedFraction = 0.5;  // rated torque as a fraction of the limit when rated_torque_nm is absent
};

DriveDefaults parseDefaults(const Ctx& c, const YAML::Node& n) {
  DriveDefaults d;
  if (!n) return d;
  const std::string w = "drive_defaults";
  checkKeys(c, n, w,
            {"counts_per_rev", "zero_counts", "sign", "damping_nms_per_rad", "rated_fraction_of_limit"});
  if (n["counts_per_rev"]) d.countsPerRev = getDouble(c, n["counts_per_rev"], w + ".counts_per_rev", 1, 1e12);
  if (n["zero_counts"]) d.zeroCounts = getInt(c, n["zero_counts"], w + ".zero_counts", INT32_MIN, INT32_MAX);
  if (n["sign"]) {
    d.sign = static_cast<int>(getInt(c, n["sign"], w + ".sign", -1, 1));
    if (d.sign == 0) c.fail(w + ".sign", "must be +1 or -1");
  }
  if (n["damping_nms_per_rad"])
    d.dampingNmsPerRad = getDouble(c, n["damping_nms_per_rad"], w + ".damping_nms_per_rad", 0, 1e4);
  if (n["rated_fraction_of_limit"])
    d.ratedFraction = getDouble(c, n["rated_fraction_of_limit"], w + ".rated_fraction_of_limit", 1e-3, 1);
  return d;
}

DriveConfig parseDrive(const Ctx& c, const YAML::Node& n, const std::string& w, const DriveDefaults& d) {
  checkKeys(c, n, w,
            {"joint", "node_id", "torque_limit_nm", "rated_torque_nm", "counts_per_rev", "zero_counts",
             "sign", "damping_nms_per_rad"});
  DriveConfig dc;
  dc.joint = getString(c, require(c, n, "joint", w), w + ".joint");
  dc.nodeId = static_cast<uint8_t>(getInt(c, require(c, n, "node_id", w), w + ".node_id", 1, 127));
  dc.torqueLimitNm = getDouble(c, require(c, n, "torque_limit_nm", w), w + ".torque_limit_nm", 1e-6, 1e5);
  dc.scaling.ratedTorqueNm = n["rated_torque_nm"]
                                 ? getDouble(c, n["rated_torque_nm"], w + ".rated_torque_nm", 1e-6, 1e5)
                                 : dc.torqueLimitNm * d.ratedFraction;
  // The limit must be representable in the int16 per-mille target torque.
  if (dc.torqueLimitNm / dc.scaling.ratedTorqueNm * 1000.0 > 32767.0)
    c.fail(w + ".torque_limit_nm", "limit exceeds 32.767 x rated torque (int16 per mille range)");
  const double cpr = n["counts_per_rev"] ? getDouble(c, n["counts_per_rev"], w + ".counts_per_rev", 1, 1e12)
                                         : d.countsPerRev;
  dc.scaling.countsPerRad = cpr / kTwoPi;
  dc.scaling.zeroCounts = static_cast<int32_t>(
      n["zero_counts"] ? getInt(c, n["zero_counts"], w + ".zero_counts", INT32_MIN, INT32_MAX)
                       : d.zeroCounts);
  dc.scaling.sign = d.sign;
  if (n["sign"]) {
    dc.scaling.sign = static_cast<int>(getInt(c, n["sign"], w + ".sign", -1, 1));
    if (dc.scaling.sign == 0) c.fail(w + ".sign", "must be +1 or -1");
  }
  dc.dampingNmsPerRad = n["damping_nms_per_rad"]
                            ? getDouble(c, n["damping_nms_per_rad"], w + ".damping_nms_per_rad", 0, 1e4)
                            : d.dampingNmsPerRad;
  return dc;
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

namespace {

YAML::Node loadYaml(const std::string& text, const Ctx& c) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    c.fail("<yaml>", std::string("parse error: ") + e.what());
  }
  if (!root || root.IsNull()) c.fail("<top level>", "file is empty");
  if (!root.IsMap()) c.fail("<top level>", "expected a mapping");
  return root;
}

std::string readText(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw BusConfigError(path + ": cannot open " + what);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `base: FILE` (relative to the including file): the base plan with this file's keys on top; the
// `timing` and `drive_defaults` maps are merged key by key, every other key replaces the base's.
YAML::Node resolveBase(YAML::Node root, const std::string& path, int depth) {
  const Ctx c{path};
  if (!root["base"]) return root;
  if (depth >= 4) c.fail("base", "more than 4 levels of base files (a loop?)");
  if (!root["base"].IsScalar()) c.fail("base", "expected a file name");
  std::filesystem::path base = root["base"].as<std::string>();
  if (base.is_relative()) base = std::filesystem::path(path).parent_path() / base;
  const std::string base_path = base.lexically_normal().string();
  YAML::Node merged =
      resolveBase(loadYaml(readText(base_path, "base bus file (base: of " + path + ")"), Ctx{base_path}),
                  base_path, depth + 1);
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key == "base") continue;
    if ((key == "timing" || key == "drive_defaults") && kv.second.IsMap() && merged[key] &&
        merged[key].IsMap()) {
      for (const auto& inner : kv.second) merged[key][inner.first.as<std::string>()] = inner.second;
    } else {
      merged[key] = kv.second;
    }
  }
  return merged;
}

}  // namespace

BusPlan parseBusPlanNode(const YAML::Node& root, const std::string& source);

BusPlan parseBusPlan(const std::string& text, const std::string& source) {
  const Ctx c{source};
  const YAML::Node root = loadYaml(text, c);
  if (root["base"]) c.fail("base", "a base file is resolved only when the bus file is loaded from a path");
  return parseBusPlanNode(root, source);
}

BusPlan parseBusPlanNode(const YAML::Node& root, const std::string& source) {
  const Ctx c{source};
  checkKeys(c, root, "",
            {"rate_hz", "load_limit", "transport", "run_dir", "userspace_quantum_us", "master_node_id",
             "timing", "safe_state", "drive_defaults", "buses"});
  BusPlan p;
  p.sourceFile = source;
  if (root["rate_hz"]) p.rateHz = getDouble(c, root["rate_hz"], "rate_hz", 1, 10000);
  if (root["load_limit"]) p.loadLimit = getDouble(c, root["load_limit"], "load_limit", 0.01, 1.0);
  if (root["transport"]) {
    const std::string t = getString(c, root["transport"], "transport");
    if (t == "socketcan")
      p.transport = toro::can::BusConfig::Kind::SocketCan;
    else if (t == "userspace")
      p.transport = toro::can::BusConfig::Kind::UserSpace;
    else
      c.fail("transport", "'" + t + "' is not one of socketcan, userspace");
  }
  if (root["run_dir"] && !root["run_dir"].IsNull()) p.runDir = root["run_dir"].as<std::string>();
  if (root["userspace_quantum_us"])
    p.userspaceQuantumUs =
        static_cast<uint32_t>(getInt(c, root["userspace_quantum_us"], "userspace_quantum_us", 0, 1000));
  if (root["master_node_id"])
    p.masterNodeId = static_cast<uint8_t>(getInt(c, root["master_node_id"], "master_node_id", 1, 127));
  if (const YAML::Node t = root["timing"]) {
    checkKeys(
        c, t, "timing",
        {"drive_heartbeat_ms", "master_heartbeat_ms", "drive_consumer_timeout_ms", "heartbeat_timeout_ms",
         "pdo_timeout_ms", "sdo_timeout_ms", "sdo_retries", "enable_timeout_ms", "feedback_wait_us"});
    auto ms = [&](const char* k, auto& dst, long long lo, long long hi) {
      if (t[k])
        dst = static_cast<std::remove_reference_t<decltype(dst)>>(
            getInt(c, t[k], std::string("timing.") + k, lo, hi));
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
  }
  if (p.heartbeatTimeoutMs <= p.driveHeartbeatMs)
    c.fail("timing.heartbeat_timeout_ms",
           "must be longer than timing.drive_heartbeat_ms (" + std::to_string(p.driveHeartbeatMs) + ")");
  if (p.driveConsumerTimeoutMs != 0 && p.driveConsumerTimeoutMs <= p.masterHeartbeatMs)
    c.fail("timing.drive_consumer_timeout_ms", "must be longer than timing.master_heartbeat_ms (" +
                                                   std::to_string(p.masterHeartbeatMs) + ") or 0");
  if (p.pdoTimeoutMs * p.rateHz / 1000.0 < 1.0)
    c.fail("timing.pdo_timeout_ms", "shorter than one cycle at rate_hz");
  if (root["safe_state"]) {
    const std::string s = getString(c, root["safe_state"], "safe_state");
    if (s == "damping")
      p.safeState = SafeStateMode::Damping;
    else if (s == "quick_stop")
      p.safeState = SafeStateMode::QuickStop;
    else
      c.fail("safe_state", "'" + s + "' is not one of damping, quick_stop");
  }
  const DriveDefaults defaults = parseDefaults(c, root["drive_defaults"]);
  const YAML::Node buses = require(c, root, "buses", "");
  if (!buses.IsSequence() || buses.size() == 0) c.fail("buses", "must be a non-empty list");
  std::set<std::string> joints, busNames, interfaces;
  for (std::size_t i = 0; i < buses.size(); ++i) {
    const std::string w = "buses[" + std::to_string(i) + "]";
    const YAML::Node b = buses[i];
    checkKeys(c, b, w, {"name", "interface", "nominal_bitrate", "data_bitrate", "drives", "sensors"});
    BusDescription bd;
    bd.name = getString(c, require(c, b, "name", w), w + ".name");
    bd.interface = getString(c, require(c, b, "interface", w), w + ".interface");
    if (!busNames.insert(bd.name).second) c.fail(w + ".name", "duplicate bus name '" + bd.name + "'");
    if (!interfaces.insert(bd.interface).second)
      c.fail(w + ".interface", "interface '" + bd.interface + "' used twice");
    if (b["nominal_bitrate"])
      bd.nominalBitrate =
          static_cast<uint32_t>(getInt(c, b["nominal_bitrate"], w + ".nominal_bitrate", 10000, 1000000));
    if (b["data_bitrate"])
      bd.dataBitrate =
          static_cast<uint32_t>(getInt(c, b["data_bitrate"], w + ".data_bitrate", 10000, 12000000));
    if (bd.dataBitrate < bd.nominalBitrate)
      c.fail(w + ".data_bitrate", "must be >= nominal_bitrate (" + std::to_string(bd.nominalBitrate) + ")");
    std::set<unsigned> nodes;
    if (const YAML::Node ds = b["drives"]) {
      if (!ds.IsSequence()) c.fail(w + ".drives", "must be a list");
      for (std::size_t j = 0; j < ds.size(); ++j) {
        const std::string wd = w + ".drives[" + std::to_string(j) + "]";
        DriveConfig dc = parseDrive(c, ds[j], wd, defaults);
        if (!joints.insert(dc.joint).second) c.fail(wd + ".joint", "joint '" + dc.joint + "' appears twice");
        if (dc.nodeId == p.masterNodeId) c.fail(wd + ".node_id", "equals master_node_id");
        if (!nodes.insert(dc.nodeId).second)
          c.fail(wd + ".node_id",
                 "node id " + std::to_string(dc.nodeId) + " used twice on bus '" + bd.name + "'");
        bd.drives.push_back(std::move(dc));
      }
    }
    if (const YAML::Node ss = b["sensors"]) {
      if (!ss.IsSequence()) c.fail(w + ".sensors", "must be a list");
      for (std::size_t j = 0; j < ss.size(); ++j) {
        const std::string ws = w + ".sensors[" + std::to_string(j) + "]";
        checkKeys(c, ss[j], ws, {"name", "type", "node_id"});
        SensorConfig sc;
        sc.name = getString(c, require(c, ss[j], "name", ws), ws + ".name");
        const std::string t = getString(c, require(c, ss[j], "type", ws), ws + ".type");
        if (t == "imu")
          sc.type = SensorType::Imu;
        else if (t == "ft")
          sc.type = SensorType::ForceTorque;
        else
          c.fail(ws + ".type", "'" + t + "' is not one of imu, ft");
        sc.nodeId =
            static_cast<uint8_t>(getInt(c, require(c, ss[j], "node_id", ws), ws + ".node_id", 1, 127));
        if (sc.nodeId == p.masterNodeId) c.fail(ws + ".node_id", "equals master_node_id");
        if (!nodes.insert(sc.nodeId).second)
          c.fail(ws + ".node_id",
                 "node id " + std::to_string(sc.nodeId) + " used twice on bus '" + bd.name + "'");
        bd.sensors.push_back(std::move(sc));
      }
    }
    if (bd.drives.empty() && bd.sensors.empty()) c.fail(w, "bus has neither drives nor sensors");
    p.buses.push_back(std::move(bd));
  }
  return p;
}

BusPlan loadBusPlan(const std::string& path) {
  const YAML::Node root = resolveBase(loadYaml(readText(path, "bus file"), Ctx{path}), path, 0);
  return parseBusPlanNode(root, path);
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
