#include <toro/posture/scenario.hpp>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace toro::posture {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// Error context: the source name plus the dotted key path of the node being read.
struct Reader {
  std::string source;

  [[noreturn]] void fail(const std::string& key, const YAML::Node& node, const std::string& what) const {
    std::ostringstream os;
    os << source << ": " << key;
    if (node.IsDefined() && node.Mark().line >= 0) os << " (line " << node.Mark().line + 1 << ")";
    os << ": " << what;
    throw ScenarioError(os.str());
  }

  void requireMap(const YAML::Node& node, const std::string& key) const {
    if (!node.IsMap()) fail(key, node, "expected a mapping");
  }

  // Every key of `node` must be one of `allowed` (catches typos that would otherwise be ignored).
  void onlyKeys(const YAML::Node& node, const std::string& key, const std::set<std::string>& allowed) const {
    for (const auto& kv : node) {
      const std::string k = kv.first.as<std::string>();
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(key.empty() ? k : key + "." + k, kv.first, "unknown key (allowed: " + list + ")");
      }
    }
  }

  YAML::Node required(const YAML::Node& parent, const std::string& parent_key,
                      const std::string& name) const {
    const YAML::Node n = parent[name];
    if (!n) fail(parent_key.empty() ? name : parent_key + "." + name, parent, "missing required key");
    return n;
  }

  double number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(key, node, "expected a number");
    double v = 0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, node, "expected a number, got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(key, node, "must be finite (got " + node.Scalar() + ")");
    return v;
  }

  int integer(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(key, node, "expected an integer");
    try {
      return node.as<int>();
    } catch (const YAML::Exception&) {
      fail(key, node, "expected an integer, got '" + node.Scalar() + "'");
    }
  }

  std::string text(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Scalar().empty()) fail(key, node, "expected a non-empty string");
    return node.Scalar();
  }

  Eigen::Vector3d vec3(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence() || node.size() != 3) fail(key, node, "expected a sequence of 3 numbers [x, y, z]");
    return {number(node[0], key + "[0]"), number(node[1], key + "[1]"), number(node[2], key + "[2]")};
  }

  double positive(const YAML::Node& node, const std::string& key) const {
    const double v = number(node, key);
    if (!(v > 0)) fail(key, node, "must be > 0");
    return v;
  }

  // name -> value mapping; `scale` converts units (e.g. degrees to radians).
  std::vector<std::pair<std::string, double>> namedNumbers(const YAML::Node& node, const std::string& key,
                                                           double scale, bool must_be_positive) const {
    std::vector<std::pair<std::string, double>> out;
    if (node.IsNull()) return out;
    requireMap(node, key);
    for (const auto& kv : node) {
      const std::string name = kv.first.as<std::string>();
      const double v =
          must_be_positive ? positive(kv.second, key + "." + name) : number(kv.second, key + "." + name);
      out.emplace_back(name, v * scale);
    }
    return out;
  }
};

// Adds `entries` to `out`, refusing a joint set twice (directly or through a symmetric entry).
void mergeUnique(const Reader& r, const YAML::Node& at, const std::string& key,
                 std::vector<std::pair<std::string, double>>& out,
                 const std::vector<std::pair<std::string, double>>& entries) {
  for (const auto& e : entries) {
    for (const auto& o : out) {
      if (o.first == e.first) r.fail(key, at, "joint '" + e.first + "' is given twice");
    }
    out.push_back(e);
  }
}

std::vector<std::pair<std::string, double>> bothSides(const std::vector<std::pair<std::string, double>>& in) {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& [name, v] : in) {
    out.emplace_back("r_" + name, v);
    out.emplace_back("l_" + name, v);
  }
  return out;
}

Scenario parseRoot(const YAML::Node& root, const std::string& source) {
  const Reader r{source};
  if (!root.IsMap()) r.fail("<document>", root, "expected a mapping at the top level");
  r.onlyKeys(root, "", {"name", "feet", "com", "hands", "nominal", "solver"});

  Scenario s;
  s.source = source;
  s.name = r.text(r.required(root, "", "name"), "name");

  // feet
  const YAML::Node feet = r.required(root, "", "feet");
  if (!feet.IsSequence() || feet.size() == 0) r.fail("feet", feet, "expected a non-empty sequence of feet");
  for (std::size_t i = 0; i < feet.size(); ++i) {
    const std::string key = "feet[" + std::to_string(i) + "]";
    r.requireMap(feet[i], key);
    r.onlyKeys(feet[i], key, {"frame", "position", "yaw_deg"});
    FootTarget f;
    f.frame = r.text(r.required(feet[i], key, "frame"), key + ".frame");
    f.position = r.vec3(r.required(feet[i], key, "position"), key + ".position");
    if (feet[i]["yaw_deg"]) f.yaw = r.number(feet[i]["yaw_deg"], key + ".yaw_deg") * kDegToRad;
    s.feet.push_back(f);
  }

  // com
  const YAML::Node com = r.required(root, "", "com");
  r.requireMap(com, "com");
  r.onlyKeys(com, "com", {"position", "axes"});
  s.com = r.vec3(r.required(com, "com", "position"), "com.position");
  if (com["axes"]) {
    const YAML::Node axes = com["axes"];
    if (!axes.IsSequence() || axes.size() == 0)
      r.fail("com.axes", axes, "expected a non-empty list of x, y, z");
    s.com_axes = {false, false, false};
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const std::string a = r.text(axes[i], "com.axes[" + std::to_string(i) + "]");
      const int idx = a == "x" ? 0 : a == "y" ? 1 : a == "z" ? 2 : -1;
      if (idx < 0)
        r.fail("com.axes[" + std::to_string(i) + "]", axes[i], "expected x, y or z, got '" + a + "'");
      if (s.com_axes[idx]) r.fail("com.axes", axes, "axis '" + a + "' listed twice");
      s.com_axes[idx] = true;
    }
  }

  // hands (optional: standing has none)
  if (const YAML::Node hands = root["hands"]; hands && !hands.IsNull()) {
    if (!hands.IsSequence()) r.fail("hands", hands, "expected a sequence of point contacts");
    for (std::size_t i = 0; i < hands.size(); ++i) {
      const std::string key = "hands[" + std::to_string(i) + "]";
      r.requireMap(hands[i], key);
      r.onlyKeys(hands[i], key, {"frame", "position"});
      PointTarget h;
      h.frame = r.text(r.required(hands[i], key, "frame"), key + ".frame");
      h.position = r.vec3(r.required(hands[i], key, "position"), key + ".position");
      s.hands.push_back(h);
    }
  }

  // nominal posture (optional)
  if (const YAML::Node nom = root["nominal"]; nom && !nom.IsNull()) {
    r.requireMap(nom, "nominal");
    r.onlyKeys(nom, "nominal",
               {"base_rpy_deg", "base_orientation_weight", "joints_deg", "symmetric_joints_deg", "weights",
                "symmetric_weights"});
    if (nom["base_rpy_deg"])
      s.nominal_base_rpy = r.vec3(nom["base_rpy_deg"], "nominal.base_rpy_deg") * kDegToRad;
    if (nom["base_orientation_weight"])
      s.base_orientation_weight =
          r.positive(nom["base_orientation_weight"], "nominal.base_orientation_weight");
    if (nom["joints_deg"])
      mergeUnique(r, nom["joints_deg"], "nominal.joints_deg", s.nominal_joints,
                  r.namedNumbers(nom["joints_deg"], "nominal.joints_deg", kDegToRad, false));
    if (nom["symmetric_joints_deg"])
      mergeUnique(r, nom["symmetric_joints_deg"], "nominal.symmetric_joints_deg", s.nominal_joints,
                  bothSides(r.namedNumbers(nom["symmetric_joints_deg"], "nominal.symmetric_joints_deg",
                                           kDegToRad, false)));
    if (nom["weights"])
      mergeUnique(r, nom["weights"], "nominal.weights", s.joint_weights,
                  r.namedNumbers(nom["weights"], "nominal.weights", 1.0, true));
    if (nom["symmetric_weights"])
      mergeUnique(
          r, nom["symmetric_weights"], "nominal.symmetric_weights", s.joint_weights,
          bothSides(r.namedNumbers(nom["symmetric_weights"], "nominal.symmetric_weights", 1.0, true)));
  }

  // solver settings (optional)
  if (const YAML::Node sol = root["solver"]; sol && !sol.IsNull()) {
    r.requireMap(sol, "solver");
    r.onlyKeys(sol, "solver", {"max_iterations", "tolerance", "limit_margin", "damping"});
    if (sol["max_iterations"]) {
      s.solver.max_iterations = r.integer(sol["max_iterations"], "solver.max_iterations");
      if (s.solver.max_iterations < 1 || s.solver.max_iterations > 100000)
        r.fail("solver.max_iterations", sol["max_iterations"], "must be in [1, 100000]");
    }
    if (sol["tolerance"]) s.solver.tolerance = r.positive(sol["tolerance"], "solver.tolerance");
    if (sol["limit_margin"]) {
      s.solver.limit_margin = r.number(sol["limit_margin"], "solver.limit_margin");
      if (s.solver.limit_margin < 0 || s.solver.limit_margin > 0.1)
        r.fail("solver.limit_margin", sol["limit_margin"], "must be in [0, 0.1] rad");
    }
    if (sol["damping"]) {
      s.solver.damping = r.number(sol["damping"], "solver.damping");
      if (s.solver.damping < 0) r.fail("solver.damping", sol["damping"], "must be >= 0");
    }
  }
  return s;
}

}  // namespace

Scenario parseScenario(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source_name + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                        ": " + e.msg);
  }
  try {
    return parseRoot(root, source_name);
  } catch (const YAML::Exception& e) {  // e.g. a non-scalar map key
    throw ScenarioError(source_name + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

Scenario loadScenarioFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path + ": cannot open scenario file");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ScenarioError(path + ": read error");
  return parseScenario(ss.str(), path);
}

Scenario standingScenario() {
  Scenario s;
  s.name = "stand";
  s.source = "<built-in stand>";
  s.feet = {{"r_sole", {0.0, -kHalfFeetDistance, 0.0}, 0.0}, {"l_sole", {0.0, kHalfFeetDistance, 0.0}, 0.0}};
  s.com = Eigen::Vector3d::Zero();
  s.com_axes = {true, true, false};
  // Slightly bent knees with the foot flat and the pelvis upright: hip + knee + ankle pitch = 0.
  s.nominal_joints = bothSides({{"hip_pitch", -15.0 * kDegToRad},
                                {"knee", 30.0 * kDegToRad},
                                {"ankle_pitch", -15.0 * kDegToRad},
                                {"shoulder_roll", 8.0 * kDegToRad},
                                {"elbow", 20.0 * kDegToRad}});
  return s;
}

}  // namespace toro::posture
