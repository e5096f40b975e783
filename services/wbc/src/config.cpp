#include "toro/wbc/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace toro::wbc {
namespace {

// Error context: the source and the dotted key path of the node being read.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const YAML::Node& node, const std::string& what) const {
    std::ostringstream os;
    os << source_ << ": " << (key.empty() ? "<top level>" : key);
    if (node.IsDefined() && node.Mark().line >= 0) os << " (line " << node.Mark().line + 1 << ")";
    os << ": " << what;
    throw WbcConfigError(os.str());
  }
  static std::string join(const std::string& parent, const std::string& k) {
    return parent.empty() ? k : parent + "." + k;
  }
  void requireMap(const YAML::Node& node, const std::string& key) const {
    if (!node.IsMap()) fail(key, node, "expected a mapping");
  }
  void onlyKeys(const YAML::Node& node, const std::string& key, const std::set<std::string>& allowed) const {
    for (const auto& kv : node) {
      const auto k = kv.first.as<std::string>();
      if (allowed.count(k) == 0) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(join(key, k), kv.first, "unknown key (allowed: " + list + ")");
      }
    }
  }
  YAML::Node child(const YAML::Node& parent, const std::string& parent_key, const std::string& name,
                   bool required = true) const {
    const YAML::Node n = parent[name];
    if (!n && required) fail(join(parent_key, name), parent, "missing required key");
    return n;
  }
  double number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(key, node, "expected a number");
    double v = 0.0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, node, "expected a number, got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(key, node, "must be finite, got '" + node.Scalar() + "'");
    return v;
  }
  // A number from `parent[name]` with a range check: lo < v (or lo <= v if inclusive) and v <= hi.
  double number(const YAML::Node& parent, const std::string& parent_key, const std::string& name, double lo,
                bool lo_inclusive, double hi = INFINITY) const {
    const std::string key = join(parent_key, name);
    const YAML::Node n = child(parent, parent_key, name);
    const double v = number(n, key);
    const bool ok_lo = lo_inclusive ? v >= lo : v > lo;
    if (!ok_lo || v > hi) {
      std::ostringstream os;
      os << "must be " << (lo_inclusive ? ">= " : "> ") << lo;
      if (std::isfinite(hi)) os << " and <= " << hi;
      os << ", got " << v;
      fail(key, n, os.str());
    }
    return v;
  }
  int integer(const YAML::Node& parent, const std::string& parent_key, const std::string& name, int lo,
              int hi) const {
    const std::string key = join(parent_key, name);
    const YAML::Node n = child(parent, parent_key, name);
    int v = 0;
    if (!n.IsScalar()) fail(key, n, "expected an integer");
    try {
      v = n.as<int>();
    } catch (const YAML::Exception&) {
      fail(key, n, "expected an integer, got '" + n.Scalar() + "'");
    }
    if (v < lo || v > hi) fail(key, n, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }
  // A list of exactly N numbers, each >= 0 (gains) unless allow_negative.
  template <int N>
  Eigen::Matrix<double, N, 1> vector(const YAML::Node& parent, const std::string& parent_key,
                                     const std::string& name, bool allow_negative) const {
    const std::string key = join(parent_key, name);
    const YAML::Node n = child(parent, parent_key, name);
    if (!n.IsSequence() || static_cast<int>(n.size()) != N) {
      fail(key, n, "expected a list of " + std::to_string(N) + " numbers");
    }
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) {
      v[i] = number(n[i], key + "[" + std::to_string(i) + "]");
      if (!allow_negative && v[i] < 0.0) fail(key + "[" + std::to_string(i) + "]", n[i], "must be >= 0");
    }
    return v;
  }

 private:
  std::string source_;
};

FootContactConfig readFeet(const Reader& r, const YAML::Node& node, const std::string& key) {
  r.requireMap(node, key);
  r.onlyKeys(node, key,
             {"friction", "min_normal_force", "max_normal_force", "sole_length", "sole_width", "cop_margin",
              "yaw_torque_coefficient"});
  FootContactConfig f;
  f.friction = r.number(node, key, "friction", 0.0, false, 10.0);
  f.min_normal_force = r.number(node, key, "min_normal_force", 0.0, true);
  f.max_normal_force = r.number(node, key, "max_normal_force", f.min_normal_force, false);
  f.sole_length = r.number(node, key, "sole_length", 0.0, false, 1.0);
  f.sole_width = r.number(node, key, "sole_width", 0.0, false, 1.0);
  f.cop_margin = r.number(node, key, "cop_margin", 0.0, true);
  if (2.0 * f.cop_margin >= std::min(f.sole_length, f.sole_width)) {
    r.fail(Reader::join(key, "cop_margin"), node["cop_margin"],
           "leaves no admissible CoP region inside the sole");
  }
  f.yaw_torque_coefficient = r.number(node, key, "yaw_torque_coefficient", 0.0, true);
  return f;
}

HandContactConfig readHand(const Reader& r, const YAML::Node& node, const std::string& key) {
  r.requireMap(node, key);
  r.onlyKeys(node, key, {"friction", "min_normal_force", "max_normal_force", "normal"});
  HandContactConfig h;
  h.friction = r.number(node, key, "friction", 0.0, false, 10.0);
  h.min_normal_force = r.number(node, key, "min_normal_force", 0.0, true);
  h.max_normal_force = r.number(node, key, "max_normal_force", h.min_normal_force, false);
  const Eigen::Vector3d n = r.vector<3>(node, key, "normal", true);
  if (n.norm() < 1e-6) r.fail(Reader::join(key, "normal"), node["normal"], "must be a non-zero vector");
  h.normal = n.normalized();
  return h;
}

WbcConfig parseRoot(const YAML::Node& root, const std::string& source) {
  const Reader r(source);
  r.requireMap(root, "");
  r.onlyKeys(root, "",
             {"control_period", "torque_limit_fraction", "com_impedance", "waist_impedance", "feedforward",
              "qp", "contacts", "joint_impedance", "safe_damping"});
  WbcConfig c;
  c.source = source;
  c.control_period = r.number(root, "", "control_period", 0.0, false, 1.0);
  c.torque_limit_fraction = r.number(root, "", "torque_limit_fraction", 0.0, false, 1.0);

  const YAML::Node com = r.child(root, "", "com_impedance");
  r.requireMap(com, "com_impedance");
  r.onlyKeys(com, "com_impedance", {"stiffness", "damping"});
  c.com_stiffness = r.vector<3>(com, "com_impedance", "stiffness", false);
  c.com_damping = r.vector<3>(com, "com_impedance", "damping", false);

  const YAML::Node waist = r.child(root, "", "waist_impedance");
  r.requireMap(waist, "waist_impedance");
  r.onlyKeys(waist, "waist_impedance", {"stiffness", "damping"});
  c.waist_stiffness = r.vector<3>(waist, "waist_impedance", "stiffness", false);
  c.waist_damping = r.vector<3>(waist, "waist_impedance", "damping", false);

  const YAML::Node ff = r.child(root, "", "feedforward");
  const std::string ff_name = ff.IsScalar() ? ff.Scalar() : "";
  if (ff_name == "full") {
    c.feedforward = FeedforwardMode::kFull;
  } else if (ff_name == "linear") {
    c.feedforward = FeedforwardMode::kLinear;
  } else {
    r.fail("feedforward", ff, "expected 'full' or 'linear'");
  }

  const YAML::Node qp = r.child(root, "", "qp");
  r.requireMap(qp, "qp");
  r.onlyKeys(
      qp, "qp",
      {"wrench_weights", "regularization", "even_split_weight", "max_iterations", "max_fallback_ticks"});
  c.wrench_weights = r.vector<6>(qp, "qp", "wrench_weights", false);
  if (c.wrench_weights.minCoeff() <= 0.0)
    r.fail("qp.wrench_weights", qp["wrench_weights"], "every weight must be > 0");
  c.regularization = r.number(qp, "qp", "regularization", 0.0, false);
  c.even_split_weight = qp["even_split_weight"] ? r.number(qp, "qp", "even_split_weight", 0.0, true) : 0.0;
  c.max_iterations = r.integer(qp, "qp", "max_iterations", 1, 100000);
  c.max_fallback_ticks = r.integer(qp, "qp", "max_fallback_ticks", 0, 100000);

  const YAML::Node contacts = r.child(root, "", "contacts");
  r.requireMap(contacts, "contacts");
  r.onlyKeys(contacts, "contacts", {"ramp_time", "feet", "r_hand", "l_hand"});
  c.contact_ramp_time = r.number(contacts, "contacts", "ramp_time", 0.0, false, 60.0);
  c.feet = readFeet(r, r.child(contacts, "contacts", "feet"), "contacts.feet");
  c.hands[0] = readHand(r, r.child(contacts, "contacts", "r_hand"), "contacts.r_hand");
  c.hands[1] = readHand(r, r.child(contacts, "contacts", "l_hand"), "contacts.l_hand");

  const YAML::Node ji = r.child(root, "", "joint_impedance");
  r.requireMap(ji, "joint_impedance");
  r.onlyKeys(ji, "joint_impedance", {"stiffness", "damping", "joints"});
  c.joint_stiffness_default = r.number(ji, "joint_impedance", "stiffness", 0.0, true);
  c.joint_damping_default = r.number(ji, "joint_impedance", "damping", 0.0, true);
  if (const YAML::Node joints = ji["joints"]) {
    const std::string key = "joint_impedance.joints";
    r.requireMap(joints, key);
    for (const auto& kv : joints) {
      const auto name = kv.first.as<std::string>();
      const std::string jkey = Reader::join(key, name);
      r.requireMap(kv.second, jkey);
      r.onlyKeys(kv.second, jkey, {"stiffness", "damping"});
      const double k = r.number(kv.second, jkey, "stiffness", 0.0, true);
      const double d = r.number(kv.second, jkey, "damping", 0.0, true);
      c.joint_overrides.emplace_back(name, Eigen::Vector2d(k, d));
    }
  }

  const YAML::Node sd = r.child(root, "", "safe_damping");
  r.requireMap(sd, "safe_damping");
  r.onlyKeys(sd, "safe_damping", {"default", "joints"});
  c.safe_damping_default = r.number(sd, "safe_damping", "default", 0.0, false);
  if (const YAML::Node joints = sd["joints"]) {
    const std::string key = "safe_damping.joints";
    r.requireMap(joints, key);
    for (const auto& kv : joints) {
      const auto name = kv.first.as<std::string>();
      c.safe_damping_overrides.emplace_back(name, r.number(joints, key, name, 0.0, false));
    }
  }
  return c;
}

}  // namespace

WbcConfig parseWbcConfig(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw WbcConfigError(source_name + ": YAML syntax error (line " + std::to_string(e.mark.line + 1) +
                         "): " + e.msg);
  }
  return parseRoot(root, source_name);
}

WbcConfig loadWbcConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw WbcConfigError(path + ": cannot open the wbc configuration file");
  std::ostringstream text;
  text << in.rdbuf();
  return parseWbcConfig(text.str(), path);
}

}  // namespace toro::wbc
