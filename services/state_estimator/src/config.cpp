#include "toro/state_estimator/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace toro::estimation {
namespace {

// Reads YAML with error context: the source name plus the dotted key of the node being read.
class YamlReader {
 public:
  explicit YamlReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const YAML::Node& node, const std::string& what) const {
    std::ostringstream os;
    os << source_ << ": " << (key.empty() ? "<document>" : key);
    if (node.IsDefined() && node.Mark().line >= 0) os << " (line " << node.Mark().line + 1 << ")";
    os << ": " << what;
    throw ConfigError(os.str());
  }

  void requireMap(const YAML::Node& node, const std::string& key) const {
    if (!node.IsMap()) fail(key, node, "expected a mapping");
  }

  // Every key must be known: a typo would otherwise silently leave a default in force.
  void onlyKeys(const YAML::Node& node, const std::string& key, const std::set<std::string>& allowed) const {
    requireMap(node, key);
    for (const auto& kv : node) {
      const std::string k = kv.first.as<std::string>();
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(join(key, k), kv.first, "unknown key (allowed: " + list + ")");
      }
    }
  }

  YAML::Node required(const YAML::Node& parent, const std::string& parent_key,
                      const std::string& name) const {
    const YAML::Node n = parent[name];
    if (!n) fail(join(parent_key, name), parent, "missing required key");
    return n;
  }

  double number(const YAML::Node& parent, const std::string& parent_key, const std::string& name, double lo,
                double hi, bool lo_open) const {
    const std::string key = join(parent_key, name);
    const YAML::Node n = required(parent, parent_key, name);
    if (!n.IsScalar()) fail(key, n, "expected a number");
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, n, "expected a number, got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(key, n, "must be finite (got " + n.Scalar() + ")");
    if ((lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi)) {
      std::ostringstream os;
      os << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "] (got " << n.Scalar() << ")";
      fail(key, n, os.str());
    }
    return v;
  }

  bool boolean(const YAML::Node& parent, const std::string& parent_key, const std::string& name) const {
    const std::string key = join(parent_key, name);
    const YAML::Node n = required(parent, parent_key, name);
    bool b = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, b)) fail(key, n, "expected true or false");
    return b;
  }

  static std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

 private:
  std::string source_;
};

}  // namespace

EstimatorConfig parseEstimatorConfig(const std::string& yaml_text, const std::string& source_name) {
  const YamlReader r(source_name);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(source_name + ": YAML syntax error (line " + std::to_string(e.mark.line + 1) +
                      "): " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw ConfigError(source_name + ": empty configuration");
  r.onlyKeys(root, "",
             {"version", "period", "max_time_step", "contacts", "base_filter", "com_observer", "dcm"});

  EstimatorConfig c;
  c.source = source_name;
  const double version = r.number(root, "", "version", 1, 1, false);
  (void)version;  // only version 1 exists; the range check rejects anything else
  c.period = r.number(root, "", "period", 1e-5, 0.1, false);
  c.max_time_step = r.number(root, "", "max_time_step", c.period, 1.0, false);

  const YAML::Node contacts = r.required(root, "", "contacts");
  std::set<std::string> names;
  for (const auto& n : kContactNames) names.insert(std::string(n));
  r.onlyKeys(contacts, "contacts", names);
  for (std::size_t i = 0; i < kNumContacts; ++i) {
    const std::string name(kContactNames[i]);
    const std::string key = "contacts." + name;
    const YAML::Node n = r.required(contacts, "contacts", name);
    r.onlyKeys(n, key, {"on_force", "off_force"});
    c.contacts[i].off_force = r.number(n, key, "off_force", 0.0, 1e5, false);
    c.contacts[i].on_force = r.number(n, key, "on_force", c.contacts[i].off_force, 1e5, true);
  }

  // An explicit-Euler correction gain K is stable (no overshoot) only while K * period < 1.
  const double max_gain = 0.5 / c.period;
  const YAML::Node base = r.required(root, "", "base_filter");
  r.onlyKeys(base, "base_filter",
             {"position_gain", "velocity_gain", "use_imu_acceleration", "min_foot_weight",
              "align_yaw_to_feet", "sole_half_length", "sole_half_width"});
  c.base_position_gain = r.number(base, "base_filter", "position_gain", 0.0, max_gain, true);
  c.base_velocity_gain = r.number(base, "base_filter", "velocity_gain", 0.0, max_gain, true);
  c.use_imu_acceleration = r.boolean(base, "base_filter", "use_imu_acceleration");
  c.min_foot_weight = r.number(base, "base_filter", "min_foot_weight", 0.0, 1e4, true);
  c.align_yaw_to_feet = r.boolean(base, "base_filter", "align_yaw_to_feet");
  c.sole_half_length = r.number(base, "base_filter", "sole_half_length", 0.0, 0.5, true);
  c.sole_half_width = r.number(base, "base_filter", "sole_half_width", 0.0, 0.5, true);

  const YAML::Node obs = r.required(root, "", "com_observer");
  r.onlyKeys(obs, "com_observer", {"kd", "kp"});
  c.observer_kd = r.number(obs, "com_observer", "kd", 0.0, max_gain, true);
  c.observer_kp = r.number(obs, "com_observer", "kp", 0.0, max_gain, true);

  const YAML::Node dcm = r.required(root, "", "dcm");
  r.onlyKeys(dcm, "dcm", {"com_height"});
  c.com_height = r.number(dcm, "dcm", "com_height", 0.0, 3.0, false);
  return c;
}

EstimatorConfig loadEstimatorConfig(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ConfigError(path + ": cannot open the estimator configuration file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parseEstimatorConfig(ss.str(), path);
}

}  // namespace toro::estimation
