// Strict YAML reader of the cam_optimizer configuration (see toro/cam_optimizer/config.hpp).
#include "toro/cam_optimizer/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>

namespace toro::cam {
namespace {

// One mapping of the file: knows its dotted key path, checks that only the expected keys are present
// and hands out the required ones. Every error reads "<file>: <key> (line N): <problem>".
class Section {
 public:
  Section(const std::string& source, const YAML::Node& node, std::string path)
      : source_(source), node_(node), path_(std::move(path)) {
    if (!node_.IsMap()) error(path_, node_, "expected a mapping of keys");
  }

  [[noreturn]] void error(const std::string& key, const YAML::Node& at, const std::string& problem) const {
    std::ostringstream os;
    os << source_ << ": " << (key.empty() ? "<document>" : key);
    if (at.IsDefined() && at.Mark().line >= 0) os << " (line " << at.Mark().line + 1 << ")";
    os << ": " << problem;
    throw ConfigError(os.str());
  }

  void allowOnly(std::initializer_list<const char*> keys) const {
    for (const auto& kv : node_) {
      const std::string k = kv.first.Scalar();
      bool known = false;
      for (const char* a : keys) known = known || k == a;
      if (known) continue;
      std::string list;
      for (const char* a : keys) list += std::string(list.empty() ? "" : ", ") + a;
      error(keyOf(k), kv.first, "unknown key (expected: " + list + ")");
    }
  }

  YAML::Node get(const char* name) const {
    const YAML::Node n = node_[name];
    if (!n) error(keyOf(name), node_, "required key is missing");
    return n;
  }

  Section child(const char* name) const { return Section(source_, get(name), keyOf(name)); }

  // A finite number in [lo, hi] (lo excluded when lo_open).
  double number(const char* name, double lo, double hi, bool lo_open = false) const {
    const YAML::Node n = get(name);
    const std::string key = keyOf(name);
    if (!n.IsScalar()) error(key, n, "expected a number");
    double v = 0.0;
    if (!YAML::convert<double>::decode(n, v)) error(key, n, "expected a number, got '" + n.Scalar() + "'");
    if (!std::isfinite(v)) error(key, n, "must be a finite number (got " + n.Scalar() + ")");
    const bool above = lo_open ? v > lo : v >= lo;
    if (!above || v > hi) {
      std::ostringstream os;
      os << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "] (got " << n.Scalar() << ")";
      error(key, n, os.str());
    }
    return v;
  }

  bool boolean(const char* name) const {
    const YAML::Node n = get(name);
    bool b = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, b)) {
      error(keyOf(name), n, "expected true or false");
    }
    return b;
  }

  int integer(const char* name, int lo, int hi) const {
    const double v = number(name, lo, hi);
    if (v != std::floor(v)) error(keyOf(name), get(name), "expected an integer");
    return static_cast<int>(v);
  }

  std::string keyOf(const std::string& name) const { return path_.empty() ? name : path_ + "." + name; }
  const YAML::Node& node() const { return node_; }

 private:
  const std::string& source_;
  YAML::Node node_;
  std::string path_;
};

}  // namespace

OptimizerConfig parseOptimizerConfig(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(source_name + ": YAML syntax error (line " + std::to_string(e.mark.line + 1) +
                      "): " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw ConfigError(source_name + ": the configuration is empty");

  const Section top(source_name, root, "");
  top.allowOnly({"version", "enabled", "kp", "weights", "limits", "dt", "jacobian_regularization",
                 "qp_max_iterations", "standing_hand_back_time"});
  OptimizerConfig c;
  c.source = source_name;
  top.integer("version", 1, 1);
  c.enabled = top.boolean("enabled");

  const Section kp = top.child("kp");
  kp.allowOnly({"waist", "arms"});
  c.kp_waist = kp.number("waist", 0.0, 1e3);
  c.kp_arms = kp.number("arms", 0.0, 1e3);

  const Section w = top.child("weights");
  w.allowOnly({"waist", "arms", "rate"});
  c.weight_waist = w.number("waist", 0.0, 1e6, true);
  c.weight_arms = w.number("arms", 0.0, 1e6, true);
  c.weight_rate = w.number("rate", 0.0, 1e6);

  const Section lim = top.child("limits");
  lim.allowOnly({"waist_angular_velocity", "arm_velocity_fraction"});
  c.waist_angular_velocity_limit = lim.number("waist_angular_velocity", 0.0, 20.0, true);
  c.arm_velocity_fraction = lim.number("arm_velocity_fraction", 0.0, 1.0, true);

  const Section dt = top.child("dt");
  dt.allowOnly({"min", "max"});
  c.dt_min = dt.number("min", 0.0, 1.0, true);
  c.dt_max = dt.number("max", 0.0, 1.0, true);
  if (c.dt_max < c.dt_min) {
    dt.error(dt.keyOf("max"), dt.get("max"), "must not be smaller than dt.min");
  }

  c.jacobian_regularization = top.number("jacobian_regularization", 0.0, 1e-3, true);
  c.qp_max_iterations = top.integer("qp_max_iterations", 1, 10000);
  c.standing_hand_back_time = top.number("standing_hand_back_time", 0.0, 10.0, true);
  return c;
}

OptimizerConfig loadOptimizerConfigFile(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ConfigError(path + ": cannot open the cam_optimizer configuration file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parseOptimizerConfig(ss.str(), path);
}

}  // namespace toro::cam
