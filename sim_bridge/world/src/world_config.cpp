#include "toro/sim/world_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#ifndef TORO_SIM_CONFIG_DIR
#error "TORO_SIM_CONFIG_DIR must be defined by the build"
#endif

namespace toro::sim {
namespace {

namespace fs = std::filesystem;

// Error context: the source plus the dotted key path of the node being read.
struct Reader {
  std::string source;

  [[noreturn]] void fail(const std::string& key, const YAML::Node& node, const std::string& what) const {
    std::ostringstream os;
    os << source << ": " << key;
    if (node.IsDefined() && node.Mark().line >= 0) os << " (line " << node.Mark().line + 1 << ")";
    os << ": " << what;
    throw WorldConfigError(os.str());
  }
  static std::string join(const std::string& parent, const std::string& k) {
    return parent.empty() ? k : parent + "." + k;
  }
  void requireMap(const YAML::Node& node, const std::string& key) const {
    if (!node.IsMap()) fail(key.empty() ? "<top level>" : key, node, "expected a mapping");
  }
  void onlyKeys(const YAML::Node& node, const std::string& key, const std::set<std::string>& allowed) const {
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
  double numberIn(const YAML::Node& node, const std::string& key, double lo, double hi) const {
    const double v = number(node, key);
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << "must be in [" << lo << ", " << hi << "] (got " << node.Scalar() << ")";
      fail(key, node, os.str());
    }
    return v;
  }
  double positive(const YAML::Node& node, const std::string& key) const {
    const double v = number(node, key);
    if (!(v > 0)) fail(key, node, "must be > 0 (got " + node.Scalar() + ")");
    return v;
  }
  double nonNegative(const YAML::Node& node, const std::string& key) const {
    const double v = number(node, key);
    if (v < 0) fail(key, node, "must be >= 0 (got " + node.Scalar() + ")");
    return v;
  }
  long long integer(const YAML::Node& node, const std::string& key, long long lo, long long hi) const {
    if (!node.IsScalar()) fail(key, node, "expected an integer");
    long long v = 0;
    try {
      v = node.as<long long>();
    } catch (const YAML::Exception&) {
      fail(key, node, "expected an integer, got '" + node.Scalar() + "'");
    }
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << "must be in [" << lo << ", " << hi << "] (got " << v << ")";
      fail(key, node, os.str());
    }
    return v;
  }
  bool boolean(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(key, node, "expected true or false");
    try {
      return node.as<bool>();
    } catch (const YAML::Exception&) {
      fail(key, node, "expected true or false, got '" + node.Scalar() + "'");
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
  Eigen::Vector3d positiveVec3(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence() || node.size() != 3) fail(key, node, "expected a sequence of 3 numbers [x, y, z]");
    return {positive(node[0], key + "[0]"), positive(node[1], key + "[1]"), positive(node[2], key + "[2]")};
  }
  Eigen::Vector2d vec2(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence() || node.size() != 2) fail(key, node, "expected a sequence of 2 numbers [x, y]");
    return {number(node[0], key + "[0]"), number(node[1], key + "[1]")};
  }
  // A number, or the keyword `word` (returns nullopt for the keyword).
  std::optional<double> numberOr(const YAML::Node& node, const std::string& key,
                                 const std::string& word) const {
    if (node.IsScalar() && node.Scalar() == word) return std::nullopt;
    if (!node.IsScalar()) fail(key, node, "expected a number or '" + word + "'");
    double v = 0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, node, "expected a number or '" + word + "', got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(key, node, "must be finite (got " + node.Scalar() + ")");
    return v;
  }
};

YAML::Node parseYaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw WorldConfigError(source + ": YAML syntax error (line " + std::to_string(e.mark.line + 1) +
                           "): " + e.msg);
  }
}

std::string readFile(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw WorldConfigError(path + ": cannot open " + what + " file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

JointFriction readFriction(const Reader& r, const YAML::Node& n, const std::string& key) {
  r.requireMap(n, key);
  r.onlyKeys(n, key, {"viscous", "coulomb"});
  JointFriction f;
  if (n["viscous"]) f.viscous = r.nonNegative(n["viscous"], key + ".viscous");
  if (n["coulomb"]) f.coulomb = r.nonNegative(n["coulomb"], key + ".coulomb");
  return f;
}

std::string resolvePath(const std::string& p, const std::string& base_dir) {
  const fs::path path(p);
  if (path.is_absolute() || base_dir.empty()) return path.lexically_normal().string();
  return (fs::path(base_dir) / path).lexically_normal().string();
}

}  // namespace

PhysicsConfig parsePhysicsConfig(const std::string& yaml_text, const std::string& source_name) {
  const Reader r{source_name};
  const YAML::Node root = parseYaml(yaml_text, source_name);
  r.requireMap(root, "");
  r.onlyKeys(root, "",
             {"control_period", "substeps", "gravity", "solver", "contact", "self_collision",
              "joint_friction", "sensors"});
  PhysicsConfig c;
  c.source = source_name;
  if (root["control_period"])
    c.control_period = r.numberIn(root["control_period"], "control_period", 1e-5, 0.1);
  if (root["substeps"]) c.substeps = static_cast<int>(r.integer(root["substeps"], "substeps", 1, 100));
  if (root["gravity"]) c.gravity = r.vec3(root["gravity"], "gravity");

  if (const YAML::Node s = root["solver"]) {
    r.requireMap(s, "solver");
    r.onlyKeys(s, "solver",
               {"iterations", "contact_erp", "contact_cfm", "friction_erp", "joint_limit_erp", "linear_slop",
                "max_constraint_impulse", "cone_friction", "articulated_warmstart"});
    if (s["iterations"])
      c.solver_iterations = static_cast<int>(r.integer(s["iterations"], "solver.iterations", 1, 10000));
    if (s["contact_erp"]) c.contact_erp = r.numberIn(s["contact_erp"], "solver.contact_erp", 0.0, 1.0);
    if (s["contact_cfm"]) c.contact_cfm = r.numberIn(s["contact_cfm"], "solver.contact_cfm", 0.0, 1.0);
    if (s["friction_erp"]) c.friction_erp = r.numberIn(s["friction_erp"], "solver.friction_erp", 0.0, 1.0);
    if (s["joint_limit_erp"])
      c.joint_limit_erp = r.numberIn(s["joint_limit_erp"], "solver.joint_limit_erp", 0.0, 1.0);
    if (s["linear_slop"]) c.linear_slop = r.numberIn(s["linear_slop"], "solver.linear_slop", 0.0, 0.01);
    if (s["max_constraint_impulse"])
      c.max_constraint_impulse = r.positive(s["max_constraint_impulse"], "solver.max_constraint_impulse");
    if (s["cone_friction"]) c.cone_friction = r.boolean(s["cone_friction"], "solver.cone_friction");
    if (s["articulated_warmstart"])
      c.articulated_warmstart = r.boolean(s["articulated_warmstart"], "solver.articulated_warmstart");
  }
  if (const YAML::Node s = root["contact"]) {
    r.requireMap(s, "contact");
    r.onlyKeys(s, "contact", {"restitution", "force_threshold", "collision_margin"});
    if (s["restitution"]) c.restitution = r.numberIn(s["restitution"], "contact.restitution", 0.0, 1.0);
    if (s["force_threshold"])
      c.contact_force_threshold = r.nonNegative(s["force_threshold"], "contact.force_threshold");
    if (s["collision_margin"])
      c.collision_margin = r.numberIn(s["collision_margin"], "contact.collision_margin", 1e-5, 0.04);
  }
  if (const YAML::Node s = root["self_collision"]) {
    r.requireMap(s, "self_collision");
    r.onlyKeys(s, "self_collision", {"enabled", "exclude"});
    if (s["enabled"]) c.self_collision = r.boolean(s["enabled"], "self_collision.enabled");
    if (const YAML::Node ex = s["exclude"]) {
      if (!ex.IsSequence()) r.fail("self_collision.exclude", ex, "expected a sequence of [link, link] pairs");
      for (std::size_t i = 0; i < ex.size(); ++i) {
        const std::string k = "self_collision.exclude[" + std::to_string(i) + "]";
        if (!ex[i].IsSequence() || ex[i].size() != 2) r.fail(k, ex[i], "expected a pair [link, link]");
        c.self_collision_exclude.emplace_back(r.text(ex[i][0], k + "[0]"), r.text(ex[i][1], k + "[1]"));
      }
    }
  }
  if (const YAML::Node s = root["joint_friction"]) {
    r.requireMap(s, "joint_friction");
    r.onlyKeys(s, "joint_friction", {"default", "coulomb_velocity", "joints"});
    if (s["default"]) c.default_joint_friction = readFriction(r, s["default"], "joint_friction.default");
    if (s["coulomb_velocity"])
      c.coulomb_velocity = r.positive(s["coulomb_velocity"], "joint_friction.coulomb_velocity");
    if (const YAML::Node j = s["joints"]) {
      r.requireMap(j, "joint_friction.joints");
      for (const auto& kv : j) {
        const std::string name = kv.first.as<std::string>();
        c.joint_friction[name] = readFriction(r, kv.second, "joint_friction.joints." + name);
      }
    }
  }
  if (const YAML::Node s = root["sensors"]) {
    r.requireMap(s, "sensors");
    r.onlyKeys(s, "sensors",
               {"seed", "joint_position_noise", "joint_velocity_noise", "joint_torque_noise",
                "wrench_force_noise", "wrench_torque_noise", "imu"});
    SensorNoise& n = c.noise;
    if (s["seed"]) n.seed = static_cast<std::uint64_t>(r.integer(s["seed"], "sensors.seed", 0, (1LL << 62)));
    if (s["joint_position_noise"])
      n.joint_position_noise = r.nonNegative(s["joint_position_noise"], "sensors.joint_position_noise");
    if (s["joint_velocity_noise"])
      n.joint_velocity_noise = r.nonNegative(s["joint_velocity_noise"], "sensors.joint_velocity_noise");
    if (s["joint_torque_noise"])
      n.joint_torque_noise = r.nonNegative(s["joint_torque_noise"], "sensors.joint_torque_noise");
    if (s["wrench_force_noise"])
      n.wrench_force_noise = r.nonNegative(s["wrench_force_noise"], "sensors.wrench_force_noise");
    if (s["wrench_torque_noise"])
      n.wrench_torque_noise = r.nonNegative(s["wrench_torque_noise"], "sensors.wrench_torque_noise");
    if (const YAML::Node imu = s["imu"]) {
      r.requireMap(imu, "sensors.imu");
      r.onlyKeys(imu, "sensors.imu",
                 {"gyro_noise", "gyro_bias", "accel_noise", "accel_bias", "orientation_noise"});
      if (imu["gyro_noise"]) n.imu.gyro_noise = r.nonNegative(imu["gyro_noise"], "sensors.imu.gyro_noise");
      if (imu["gyro_bias"]) n.imu.gyro_bias = r.vec3(imu["gyro_bias"], "sensors.imu.gyro_bias");
      if (imu["accel_noise"])
        n.imu.accel_noise = r.nonNegative(imu["accel_noise"], "sensors.imu.accel_noise");
      if (imu["accel_bias"]) n.imu.accel_bias = r.vec3(imu["accel_bias"], "sensors.imu.accel_bias");
      if (imu["orientation_noise"])
        n.imu.orientation_noise = r.nonNegative(imu["orientation_noise"], "sensors.imu.orientation_noise");
    }
  }
  return c;
}

PhysicsConfig loadPhysicsConfig(const std::string& path) {
  return parsePhysicsConfig(readFile(path, "physics config"), path);
}

ScenarioConfig parseScenario(const std::string& yaml_text, const std::string& source_name,
                             const std::string& base_dir) {
  const Reader r{source_name};
  const YAML::Node root = parseYaml(yaml_text, source_name);
  r.requireMap(root, "");
  r.onlyKeys(root, "", {"name", "urdf", "posture", "scene"});
  ScenarioConfig c;
  c.source = source_name;
  c.name = r.text(r.required(root, "", "name"), "name");
  c.urdf_path = resolvePath(r.text(r.required(root, "", "urdf"), "urdf"), base_dir);
  const YAML::Node posture = r.required(root, "", "posture");
  const std::string p = r.text(posture, "posture");
  c.posture_path = p == "stand" ? std::string() : resolvePath(p, base_dir);

  const YAML::Node scene = r.required(root, "", "scene");
  r.requireMap(scene, "scene");
  r.onlyKeys(scene, "scene", {"ground", "wall", "chair", "spawn_gap"});
  SceneConfig& s = c.scene;
  if (scene["spawn_gap"]) s.spawn_gap = r.numberIn(scene["spawn_gap"], "scene.spawn_gap", 0.0, 0.001);
  if (const YAML::Node g = scene["ground"]) {
    r.requireMap(g, "scene.ground");
    r.onlyKeys(g, "scene.ground", {"enabled", "friction"});
    if (g["enabled"]) s.ground.enabled = r.boolean(g["enabled"], "scene.ground.enabled");
    if (g["friction"]) s.ground.friction = r.numberIn(g["friction"], "scene.ground.friction", 0.0, 10.0);
  } else {
    r.fail("scene.ground", scene, "missing required key (write `ground: {enabled: false}` for no floor)");
  }
  if (const YAML::Node w = scene["wall"]) {
    r.requireMap(w, "scene.wall");
    r.onlyKeys(w, "scene.wall", {"distance", "friction", "size"});
    s.wall.enabled = true;
    const std::optional<double> d =
        r.numberOr(r.required(w, "scene.wall", "distance"), "scene.wall.distance", "hands");
    s.wall.at_hands = !d.has_value();
    if (d) {
      if (*d <= 0) r.fail("scene.wall.distance", w["distance"], "must be > 0 (the wall is along +x)");
      s.wall.distance = *d;
    }
    if (w["friction"]) s.wall.friction = r.numberIn(w["friction"], "scene.wall.friction", 0.0, 10.0);
    if (w["size"]) s.wall.size = r.positiveVec3(w["size"], "scene.wall.size");
  }
  if (const YAML::Node ch = scene["chair"]) {
    r.requireMap(ch, "scene.chair");
    r.onlyKeys(ch, "scene.chair", {"seat", "armrests", "friction"});
    s.chair.enabled = true;
    if (ch["friction"]) s.chair.friction = r.numberIn(ch["friction"], "scene.chair.friction", 0.0, 10.0);
    const YAML::Node seat = r.required(ch, "scene.chair", "seat");
    r.requireMap(seat, "scene.chair.seat");
    r.onlyKeys(seat, "scene.chair.seat", {"height", "center_xy", "size"});
    const std::optional<double> h =
        r.numberOr(r.required(seat, "scene.chair.seat", "height"), "scene.chair.seat.height", "contact");
    s.chair.seat_at_contact = !h.has_value();
    if (h) {
      if (*h <= 0) r.fail("scene.chair.seat.height", seat["height"], "must be > 0");
      s.chair.seat_height = *h;
    }
    if (seat["center_xy"]) s.chair.seat_center_xy = r.vec2(seat["center_xy"], "scene.chair.seat.center_xy");
    if (seat["size"]) s.chair.seat_size = r.positiveVec3(seat["size"], "scene.chair.seat.size");
    if (const YAML::Node arm = ch["armrests"]) {
      r.requireMap(arm, "scene.chair.armrests");
      r.onlyKeys(arm, "scene.chair.armrests", {"height", "size"});
      const std::optional<double> ah = r.numberOr(r.required(arm, "scene.chair.armrests", "height"),
                                                  "scene.chair.armrests.height", "hands");
      s.chair.armrests_at_hands = !ah.has_value();
      if (ah) {
        if (*ah <= 0) r.fail("scene.chair.armrests.height", arm["height"], "must be > 0");
        s.chair.armrest_height = *ah;
      }
      if (arm["size"]) s.chair.armrest_size = r.positiveVec3(arm["size"], "scene.chair.armrests.size");
    } else {
      r.fail("scene.chair.armrests", ch, "missing required key");
    }
  }
  if (s.wall.enabled && s.chair.enabled)
    r.fail("scene", scene, "a scene has either a wall or a chair, not both");
  return c;
}

ScenarioConfig loadScenario(const std::string& path) {
  const std::string text = readFile(path, "scenario");
  return parseScenario(text, path, fs::path(path).parent_path().string());
}

SensorNoise referenceSensorNoise() {
  SensorNoise n;
  n.joint_position_noise = 5e-5;
  n.joint_velocity_noise = 0.01;
  n.joint_torque_noise = 0.2;
  n.wrench_force_noise = 1.0;
  n.wrench_torque_noise = 0.05;
  n.imu.gyro_noise = 2e-3;
  n.imu.accel_noise = 0.02;
  n.imu.orientation_noise = 1e-3;
  return n;
}

std::string defaultConfigDir() {
  return TORO_SIM_CONFIG_DIR;
}
std::string defaultPhysicsConfigPath() {
  return defaultConfigDir() + "/physics.yaml";
}

std::string resolveScenarioPath(const std::string& name_or_file) {
  if (fs::is_regular_file(name_or_file)) return name_or_file;
  const fs::path shipped = fs::path(defaultConfigDir()) / "scenarios" / (name_or_file + ".yaml");
  if (name_or_file.find('/') == std::string::npos && fs::is_regular_file(shipped)) return shipped.string();
  std::string names;
  std::error_code ec;
  std::vector<std::string> list;
  for (const auto& e : fs::directory_iterator(fs::path(defaultConfigDir()) / "scenarios", ec)) {
    if (e.path().extension() == ".yaml") list.push_back(e.path().stem().string());
  }
  std::sort(list.begin(), list.end());
  for (const auto& n : list) names += (names.empty() ? "" : ", ") + n;
  throw WorldConfigError("scenario '" + name_or_file +
                         "': no such file and not a shipped scenario name (shipped: " + names + ")");
}

}  // namespace toro::sim
