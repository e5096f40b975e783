// Scenario and physics YAML: the shipped files load, and every kind of bad input is refused with the
// file and key named.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "toro/sim/bullet_world_plant.hpp"
#include "toro/sim/world_config.hpp"

namespace toro::sim {
namespace {

const std::string kDir = TORO_SIM_CONFIG_DIR;

// Expects parse to throw a WorldConfigError whose message contains every fragment.
template <typename F>
void expectError(F&& parse, std::initializer_list<std::string> fragments) {
  try {
    parse();
    ADD_FAILURE() << "no error; expected one mentioning " << *fragments.begin();
  } catch (const WorldConfigError& e) {
    const std::string msg = e.what();
    for (const auto& f : fragments)
      EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
  }
}

TEST(SimWorldConfig, ShippedFilesLoadWithTheirValues) {
  const PhysicsConfig p = core::loadConfig<PhysicsConfig>(defaultPhysicsConfigPath());
  EXPECT_EQ(p.substeps, 2);
  EXPECT_EQ(p.solver_iterations, 50);
  EXPECT_DOUBLE_EQ(p.solver_residual_threshold, 0.0);
  EXPECT_DOUBLE_EQ(core::parseConfig<PhysicsConfig>("solver:\n  residual_threshold: 1.0e-10", "p.yaml")
                       .solver_residual_threshold,
                   1e-10);
  EXPECT_DOUBLE_EQ(p.control_period, 0.001);
  EXPECT_EQ(p.self_collision_exclude.size(), 4u);
  EXPECT_DOUBLE_EQ(p.default_joint_friction.coulomb, 0.2);
  for (const char* name : {"stand", "wall", "chair", "hardware_like", "free_floating"}) {
    const ScenarioConfig s = loadScenario(resolveScenarioPath(name));
    EXPECT_EQ(s.name, name);
    EXPECT_TRUE(std::ifstream(s.urdf_path).good()) << s.urdf_path;
  }
  const ScenarioConfig wall = loadScenario(resolveScenarioPath("wall"));
  EXPECT_TRUE(wall.scene.wall.enabled && wall.scene.wall.at_hands);
  EXPECT_DOUBLE_EQ(wall.scene.wall.friction, 0.8);
  const ScenarioConfig chair = loadScenario(resolveScenarioPath("chair"));
  EXPECT_TRUE(chair.scene.chair.enabled && !chair.scene.chair.seat_at_contact &&
              chair.scene.chair.armrests_at_hands);
  EXPECT_DOUBLE_EQ(chair.scene.chair.seat_height, 0.552);
  EXPECT_FALSE(loadScenario(resolveScenarioPath("free_floating")).scene.ground.enabled);
  EXPECT_TRUE(loadScenario(resolveScenarioPath("free_floating")).posture_path.empty());
}

TEST(SimWorldConfig, ScenarioNamesResolveAndUnknownNamesListTheShippedOnes) {
  EXPECT_EQ(resolveScenarioPath("wall"), kDir + "/scenarios/wall.yaml");
  const std::string file = kDir + "/scenarios/chair.yaml";
  EXPECT_EQ(resolveScenarioPath(file), file);
  expectError([] { resolveScenarioPath("sofa"); }, {"sofa", "wall", "chair", "stand"});
}

TEST(SimWorldConfig, BadPhysicsIsRefusedNamingTheKey) {
  const std::string src = "phys.yaml";
  auto parse = [&](const std::string& text) { return [=] { core::parseConfig<PhysicsConfig>(text, src); }; };
  expectError(parse("substeps: 0"), {src, "substeps", "line 1", "must be in"});
  expectError(parse("substeps: two"), {src, "substeps", "expected an integer"});
  expectError(parse("control_period: .nan"), {src, "control_period", "finite"});
  expectError(parse("control_period: -0.001"), {src, "control_period"});
  expectError(parse("gravity: [0, 0]"), {src, "gravity", "3 numbers"});
  expectError(parse("solver:\n  iterations: 0"), {src, "solver.iterations", "line 2"});
  expectError(parse("solver:\n  contact_erp: 1.5"), {src, "solver.contact_erp"});
  expectError(parse("solver:\n  residual_threshold: -1e-9"), {src, "solver.residual_threshold", "line 2"});
  expectError(parse("solver:\n  residual_threshold: .inf"), {src, "solver.residual_threshold"});
  expectError(parse("solver:\n  itertions: 5"), {src, "solver.itertions", "unknown key"});
  expectError(parse("solver: 3"), {src, "solver", "mapping"});
  expectError(parse("contact:\n  restitution: -1"), {src, "contact.restitution"});
  expectError(parse("self_collision:\n  exclude: [[pelvis]]"), {src, "self_collision.exclude[0]", "pair"});
  expectError(parse("joint_friction:\n  joints:\n    r_knee: {viscous: -1}"),
              {src, "joint_friction.joints.r_knee.viscous", ">= 0"});
  expectError(parse("joint_friction:\n  coulomb_velocity: 0"),
              {src, "joint_friction.coulomb_velocity", "> 0"});
  expectError(parse("sensors:\n  imu:\n    gyro_bias: [0, 0, inf]"), {src, "sensors.imu.gyro_bias[2]"});
  expectError(parse("sensors:\n  joint_torque_noise: -0.1"), {src, "sensors.joint_torque_noise"});
  expectError(parse("sensors:\n  seed: -3"), {src, "sensors.seed"});
  expectError(parse("substeps: [1"), {src, "YAML syntax error"});
  expectError(parse("- 1\n- 2"), {src, "mapping"});
  expectError([] { core::loadConfig<PhysicsConfig>("/nonexistent/physics.yaml"); },
              {"/nonexistent/physics.yaml", "cannot open"});
}

TEST(SimWorldConfig, BadScenarioIsRefusedNamingTheKey) {
  const std::string src = "scn.yaml";
  const std::string ok_head = "name: s\nurdf: robot.urdf\nposture: stand\n";
  auto parse = [&](const std::string& text) { return [=] { parseScenario(text, src, "/tmp"); }; };
  EXPECT_NO_THROW(parseScenario(ok_head + "scene:\n  ground: {friction: 0.5}\n", src, "/tmp"));
  EXPECT_EQ(parseScenario(ok_head + "scene:\n  ground: {}\n", src, "/tmp").urdf_path, "/tmp/robot.urdf");
  expectError(parse("urdf: a\nposture: stand\nscene: {ground: {}}"), {src, "name", "missing"});
  expectError(parse("name: s\nposture: stand\nscene: {ground: {}}"), {src, "urdf", "missing"});
  expectError(parse(ok_head), {src, "scene", "missing"});
  expectError(parse(ok_head + "scene: {}"), {src, "scene.ground", "missing"});
  expectError(parse(ok_head + "scene:\n  ground: {friction: -1}"), {src, "scene.ground.friction", "line 5"});
  expectError(parse(ok_head + "scene:\n  ground: {}\n  wall: {friction: 0.5}"),
              {src, "scene.wall.distance", "missing"});
  expectError(parse(ok_head + "scene:\n  ground: {}\n  wall: {distance: -0.5}"),
              {src, "scene.wall.distance", "> 0"});
  expectError(parse(ok_head + "scene:\n  ground: {}\n  wall: {distance: far}"),
              {src, "scene.wall.distance", "'hands'"});
  expectError(parse(ok_head + "scene:\n  ground: {}\n  wall: {distance: 1, size: [0.1, 0, 1]}"),
              {src, "scene.wall.size[1]", "> 0"});
  expectError(parse(ok_head + "scene:\n  ground: {}\n  chair: {armrests: {height: hands}}"),
              {src, "scene.chair.seat"});
  expectError(parse(ok_head + "scene:\n  ground: {}\n  chair: {seat: {height: contact}}"),
              {src, "scene.chair.armrests"});
  expectError(
      parse(ok_head + "scene:\n  ground: {}\n  chair: {seat: {height: low}, armrests: {height: hands}}"),
      {src, "scene.chair.seat.height", "'contact'"});
  expectError(parse(ok_head + "scene:\n  ground: {}\n  spawn_gap: 0.01"), {src, "scene.spawn_gap"});
  expectError(parse(ok_head + "scene:\n  ground: {}\n  table: {}"), {src, "scene.table", "unknown key"});
  expectError(
      parse(ok_head + "scene:\n  ground: {}\n  wall: {distance: 1}\n  chair: {seat: {height: contact}, "
                      "armrests: {height: hands}}"),
      {src, "scene", "not both"});
  expectError([] { loadScenario("/nonexistent/wall.yaml"); }, {"/nonexistent/wall.yaml", "cannot open"});
}

TEST(SimWorldConfig, BadReferencedFilesAreRefusedByTheFactory) {
  const PhysicsConfig phys;
  ScenarioConfig s = loadScenario(resolveScenarioPath("stand"));
  s.urdf_path = "/nonexistent/toro.urdf";
  expectError([&] { makeBulletWorldPlant(s, phys); }, {s.source, "urdf", "/nonexistent/toro.urdf"});
  s = loadScenario(resolveScenarioPath("wall"));
  s.posture_path = "/nonexistent/wall_posture.yaml";
  expectError([&] { makeBulletWorldPlant(s, phys); },
              {s.source, "posture", "/nonexistent/wall_posture.yaml"});
  PhysicsConfig bad_joint;
  bad_joint.source = "phys.yaml";
  bad_joint.joint_friction["r_kneee"] = JointFriction{1.0, 1.0};
  expectError([&] { makeBulletWorldPlant(loadScenario(resolveScenarioPath("stand")), bad_joint); },
              {"phys.yaml", "joint_friction.joints.r_kneee", "no such joint"});
  PhysicsConfig bad_pair;
  bad_pair.source = "phys.yaml";
  bad_pair.self_collision_exclude.emplace_back("pelvis", "tail");
  expectError([&] { makeBulletWorldPlant(loadScenario(resolveScenarioPath("stand")), bad_pair); },
              {"phys.yaml", "self_collision.exclude", "tail"});
  // Arms adducted into the thighs (shoulder roll -14 deg, elbows straight): the arms start inside the
  // pelvis and thighs, colliding pairs. Refused, naming the links; accepted with self-collision off.
  const std::string posture = ::testing::TempDir() + "/sim_world_arms_in_thighs.yaml";
  {
    std::ifstream in(std::string(TORO_SIM_CONFIG_DIR) + "/../../common/posture/scenarios/stand.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const auto at = text.find("shoulder_roll: 8.0");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 18, "shoulder_roll: -14.0");
    text.replace(text.find("elbow: 20.0"), 11, "elbow: 0.0");
    std::ofstream(posture) << text;
  }
  s = loadScenario(resolveScenarioPath("stand"));
  s.posture_path = posture;
  expectError([&] { makeBulletWorldPlant(s, phys); },
              {s.source, "self-collision: links", "interpenetrate", "self_collision.exclude"});
  PhysicsConfig no_self = phys;
  no_self.self_collision = false;
  EXPECT_NO_THROW(makeBulletWorldPlant(s, no_self));
  // A wall placed through the robot: refused as interpenetration, naming the scene object.
  s = loadScenario(resolveScenarioPath("wall"));
  s.scene.wall.at_hands = false;
  s.scene.wall.distance = 0.5;
  expectError([&] { makeBulletWorldPlant(s, phys); }, {s.source, "wall", "interpenetrates"});
}

}  // namespace
}  // namespace toro::sim
