#include "toro/sim/world_config.hpp"

#include <algorithm>
#include <filesystem>

#ifndef TORO_SIM_CONFIG_DIR
#error "TORO_SIM_CONFIG_DIR must be defined by the build"
#endif

namespace toro::sim {
namespace {

namespace fs = std::filesystem;
using core::Param;
using core::Range;
namespace units = core::units;

Eigen::Vector3d vec3(const Param& p, Range range, core::Unit unit) {
  const auto a = p.numbers<3>(range, unit);
  return {a[0], a[1], a[2]};
}

// An optional 3-vector: `fallback` when absent.
Eigen::Vector3d vec3Or(const Param& p, const Eigen::Vector3d& fallback, Range range, core::Unit unit) {
  return p ? vec3(p, range, unit) : fallback;
}

JointFriction readFriction(const Param& n) {
  n.allowOnly({"viscous", "coulomb"});
  JointFriction f;
  f.viscous = n.find("viscous").numberOr(f.viscous, Range::atLeast(0.0), core::Unit{"N m s/rad"});
  f.coulomb = n.find("coulomb").numberOr(f.coulomb, Range::atLeast(0.0), core::Unit{"N m"});
  return f;
}

std::string resolvePath(const std::string& p, const std::string& base_dir) {
  const fs::path path(p);
  if (path.is_absolute() || base_dir.empty()) return path.lexically_normal().string();
  return (fs::path(base_dir) / path).lexically_normal().string();
}

// A path written in the scenario: relative to `base_dir` when written in the scenario file itself, relative
// to its own file when inherited from a `base:` file.
std::string pathOf(const std::string& p, const Param& at, const Param& root, const std::string& base_dir) {
  return resolvePath(p, at.file() == root.file() ? base_dir : fs::path(at.file()).parent_path().string());
}

PhysicsConfig parsePhysics(const Param& root) {
  root.allowOnly({"control_period", "substeps", "gravity", "solver", "contact", "self_collision",
                  "joint_friction", "sensors"});
  const Range unit_interval = Range::closed(0.0, 1.0), non_negative = Range::atLeast(0.0);
  PhysicsConfig c;
  c.source = root.file();
  c.control_period =
      root.find("control_period").numberOr(c.control_period, Range::closed(1e-5, 0.1), units::kSecond);
  c.substeps = static_cast<int>(root.find("substeps").integerOr(c.substeps, 1, 100));
  c.gravity = vec3Or(root.find("gravity"), c.gravity, Range::any(), core::Unit{"m/s^2"});

  if (const Param s = root.find("solver")) {
    s.allowOnly({"iterations", "contact_erp", "contact_cfm", "friction_erp", "joint_limit_erp", "linear_slop",
                 "max_constraint_impulse", "cone_friction", "articulated_warmstart", "residual_threshold"});
    c.solver_iterations = static_cast<int>(s.find("iterations").integerOr(c.solver_iterations, 1, 10000));
    c.solver_residual_threshold =
        s.find("residual_threshold")
            .numberOr(c.solver_residual_threshold, Range::closed(0.0, 1.0), core::Unit{"m^2/s^2"});
    c.contact_erp = s.find("contact_erp").numberOr(c.contact_erp, unit_interval);
    c.contact_cfm = s.find("contact_cfm").numberOr(c.contact_cfm, unit_interval);
    c.friction_erp = s.find("friction_erp").numberOr(c.friction_erp, unit_interval);
    c.joint_limit_erp = s.find("joint_limit_erp").numberOr(c.joint_limit_erp, unit_interval);
    c.linear_slop = s.find("linear_slop").numberOr(c.linear_slop, Range::closed(0.0, 0.01), units::kMeter);
    c.max_constraint_impulse = s.find("max_constraint_impulse")
                                   .numberOr(c.max_constraint_impulse, Range::above(0.0), core::Unit{"N s"});
    c.cone_friction = s.find("cone_friction").booleanOr(c.cone_friction);
    c.articulated_warmstart = s.find("articulated_warmstart").booleanOr(c.articulated_warmstart);
  }
  if (const Param s = root.find("contact")) {
    s.allowOnly({"restitution", "force_threshold", "collision_margin"});
    c.restitution = s.find("restitution").numberOr(c.restitution, unit_interval);
    c.contact_force_threshold =
        s.find("force_threshold").numberOr(c.contact_force_threshold, non_negative, units::kNewton);
    c.collision_margin =
        s.find("collision_margin").numberOr(c.collision_margin, Range::closed(1e-5, 0.04), units::kMeter);
  }
  if (const Param s = root.find("self_collision")) {
    s.allowOnly({"enabled", "exclude"});
    c.self_collision = s.find("enabled").booleanOr(c.self_collision);
    if (const Param ex = s.find("exclude")) {
      if (!ex.isList()) ex.fail("expected a sequence of [link, link] pairs");
      for (const Param& pair : ex.items()) {
        if (!pair.isList() || pair.items().size() != 2) pair.fail("expected a pair [link, link]");
        c.self_collision_exclude.emplace_back(pair.items()[0].nonEmptyText(), pair.items()[1].nonEmptyText());
      }
    }
  }
  if (const Param s = root.find("joint_friction")) {
    s.allowOnly({"default", "coulomb_velocity", "joints"});
    if (const Param d = s.find("default")) c.default_joint_friction = readFriction(d);
    c.coulomb_velocity =
        s.find("coulomb_velocity").numberOr(c.coulomb_velocity, Range::above(0.0), core::Unit{"rad/s"});
    if (const Param j = s.find("joints")) {
      for (const auto& [name, f] : j.entries()) c.joint_friction[name] = readFriction(f);
    }
  }
  if (const Param s = root.find("sensors")) {
    s.allowOnly({"seed", "joint_position_noise", "joint_velocity_noise", "joint_torque_noise",
                 "wrench_force_noise", "wrench_torque_noise", "imu"});
    SensorNoise& n = c.noise;
    n.seed =
        static_cast<std::uint64_t>(s.find("seed").integerOr(static_cast<long long>(n.seed), 0, (1LL << 62)));
    n.joint_position_noise =
        s.find("joint_position_noise").numberOr(n.joint_position_noise, non_negative, units::kRadian);
    n.joint_velocity_noise =
        s.find("joint_velocity_noise").numberOr(n.joint_velocity_noise, non_negative, core::Unit{"rad/s"});
    n.joint_torque_noise =
        s.find("joint_torque_noise").numberOr(n.joint_torque_noise, non_negative, core::Unit{"N m"});
    n.wrench_force_noise =
        s.find("wrench_force_noise").numberOr(n.wrench_force_noise, non_negative, units::kNewton);
    n.wrench_torque_noise =
        s.find("wrench_torque_noise").numberOr(n.wrench_torque_noise, non_negative, core::Unit{"N m"});
    if (const Param imu = s.find("imu")) {
      imu.allowOnly({"gyro_noise", "gyro_bias", "accel_noise", "accel_bias", "orientation_noise"});
      n.imu.gyro_noise = imu.find("gyro_noise").numberOr(n.imu.gyro_noise, non_negative, core::Unit{"rad/s"});
      n.imu.gyro_bias = vec3Or(imu.find("gyro_bias"), n.imu.gyro_bias, Range::any(), core::Unit{"rad/s"});
      n.imu.accel_noise =
          imu.find("accel_noise").numberOr(n.imu.accel_noise, non_negative, core::Unit{"m/s^2"});
      n.imu.accel_bias = vec3Or(imu.find("accel_bias"), n.imu.accel_bias, Range::any(), core::Unit{"m/s^2"});
      n.imu.orientation_noise =
          imu.find("orientation_noise").numberOr(n.imu.orientation_noise, non_negative, units::kRadian);
    }
  }
  return c;
}

// A height/distance that is a positive number or a keyword (nullopt).
std::optional<double> placedAt(const Param& p, std::string_view word, const char* hint) {
  const std::optional<double> v = p.numberOrWord(word, Range::any(), units::kMeter);
  if (v && *v <= 0) p.fail(std::string("must be > 0") + hint);
  return v;
}

ScenarioConfig parseScenarioRoot(const Param& root, const std::string& base_dir) {
  root.allowOnly({"name", "urdf", "posture", "scene"});
  const Range friction = Range::closed(0.0, 10.0), positive = Range::above(0.0);
  ScenarioConfig c;
  c.source = root.file();
  c.name = root.at("name").nonEmptyText();
  const Param urdf = root.at("urdf");
  c.urdf_path = pathOf(urdf.nonEmptyText(), urdf, root, base_dir);
  const Param posture = root.at("posture");
  const std::string p = posture.nonEmptyText();
  c.posture_path = p == "stand" ? std::string() : pathOf(p, posture, root, base_dir);

  const Param scene = root.at("scene");
  scene.allowOnly({"ground", "wall", "chair", "spawn_gap"});
  SceneConfig& s = c.scene;
  s.spawn_gap = scene.find("spawn_gap").numberOr(s.spawn_gap, Range::closed(0.0, 0.001), units::kMeter);
  if (const Param g = scene.find("ground")) {
    g.allowOnly({"enabled", "friction"});
    s.ground.enabled = g.find("enabled").booleanOr(s.ground.enabled);
    s.ground.friction = g.find("friction").numberOr(s.ground.friction, friction);
  } else {
    g.fail("required: missing required key (write `ground: {enabled: false}` for no floor)");
  }
  if (const Param w = scene.find("wall")) {
    w.allowOnly({"distance", "friction", "size"});
    s.wall.enabled = true;
    const std::optional<double> d = placedAt(w.at("distance"), "hands", " (the wall is along +x)");
    s.wall.at_hands = !d.has_value();
    if (d) s.wall.distance = *d;
    s.wall.friction = w.find("friction").numberOr(s.wall.friction, friction);
    s.wall.size = vec3Or(w.find("size"), s.wall.size, positive, units::kMeter);
  }
  if (const Param ch = scene.find("chair")) {
    ch.allowOnly({"seat", "armrests", "friction"});
    s.chair.enabled = true;
    s.chair.friction = ch.find("friction").numberOr(s.chair.friction, friction);
    const Param seat = ch.at("seat");
    seat.allowOnly({"height", "center_xy", "size"});
    const std::optional<double> h = placedAt(seat.at("height"), "contact", "");
    s.chair.seat_at_contact = !h.has_value();
    if (h) s.chair.seat_height = *h;
    if (const Param xy = seat.find("center_xy")) {
      const auto a = xy.numbers<2>(Range::any(), units::kMeter);
      s.chair.seat_center_xy = {a[0], a[1]};
    }
    s.chair.seat_size = vec3Or(seat.find("size"), s.chair.seat_size, positive, units::kMeter);
    const Param arm = ch.at("armrests");
    arm.allowOnly({"height", "size"});
    const std::optional<double> ah = placedAt(arm.at("height"), "hands", "");
    s.chair.armrests_at_hands = !ah.has_value();
    if (ah) s.chair.armrest_height = *ah;
    s.chair.armrest_size = vec3Or(arm.find("size"), s.chair.armrest_size, positive, units::kMeter);
  }
  if (s.wall.enabled && s.chair.enabled) scene.fail("a scene has either a wall or a chair, not both");
  return c;
}

}  // namespace

PhysicsConfig PhysicsConfig::fromParams(const Param& root) {
  return parsePhysics(root);
}

ScenarioConfig parseScenario(const std::string& yaml_text, const std::string& source_name,
                             const std::string& base_dir) {
  return parseScenarioRoot(core::parseParams(yaml_text, source_name), base_dir);
}

ScenarioConfig loadScenario(const std::string& path) {
  return parseScenarioRoot(core::loadParams(path, "scenario file"), fs::path(path).parent_path().string());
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
