// toro_model: inspect the robot model and solve initial postures from the command line.
//   toro_model info <urdf> [--posture zero|stand|<scenario.yaml>]
//   toro_model ik <urdf> <scenario.yaml>
// Exit codes: 0 ok, 1 bad input (URDF, YAML) or IK not converged, CLI11's codes for bad arguments.
#include <toro/model/model.hpp>
#include <toro/posture/scenario.hpp>
#include <toro/posture/solver.hpp>

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

namespace {

using toro::model::Model;
using toro::posture::PostureSolution;

constexpr double kRadToDeg = 180.0 / M_PI;

void printJointLimits(const Model& m) {
  std::printf("joints: %d\n", m.njoints);
  std::printf("  %3s  %-18s %10s %10s %12s %12s\n", "#", "name", "lower[deg]", "upper[deg]", "vel[rad/s]",
              "effort[Nm]");
  for (int j = 0; j < m.njoints; ++j) {
    std::printf("  %3d  %-18s %10.2f %10.2f %12.4f %12.2f\n", j,
                m.joint_names[static_cast<std::size_t>(j)].c_str(), m.lower_position_limit(j) * kRadToDeg,
                m.upper_position_limit(j) * kRadToDeg, m.velocity_limit(j), m.effort_limit(j));
  }
}

void printFrame(const Model& m, toro::model::Data& d, const char* name) {
  const int f = m.findFrame(name);
  if (f < 0) return;
  const Eigen::Vector3d p = toro::model::framePose(m, d, f).translation();
  std::printf("  %-16s [% .4f, % .4f, % .4f] m\n", name, p.x(), p.y(), p.z());
}

void printPosture(const Model& m, const Eigen::VectorXd& q) {
  toro::model::Data d(m);
  toro::model::forwardKinematics(m, d, q);
  const Eigen::Quaterniond qb(q(6), q(3), q(4), q(5));
  const Eigen::Vector3d rpy = toro::posture::rollPitchYaw(qb.toRotationMatrix()) * kRadToDeg;
  std::printf("base position: [% .4f, % .4f, % .4f] m\n", q(0), q(1), q(2));
  std::printf("base rpy:      [% .2f, % .2f, % .2f] deg\n", rpy.x(), rpy.y(), rpy.z());
  std::printf("  %3s  %-18s %10s %10s %10s\n", "#", "joint", "q[deg]", "lower", "upper");
  for (int j = 0; j < m.njoints; ++j) {
    std::printf("  %3d  %-18s %10.2f %10.2f %10.2f\n", j, m.joint_names[static_cast<std::size_t>(j)].c_str(),
                q(m.jointIdxQ(j)) * kRadToDeg, m.lower_position_limit(j) * kRadToDeg,
                m.upper_position_limit(j) * kRadToDeg);
  }
  const Eigen::Vector3d c = toro::model::centerOfMass(m, d);
  std::printf("CoM:           [% .4f, % .4f, % .4f] m\n", c.x(), c.y(), c.z());
  std::printf("frames:\n");
  for (const char* f : {"r_sole", "l_sole", "r_hand_contact", "l_hand_contact", "head"}) printFrame(m, d, f);
}

void printResiduals(const PostureSolution& s) {
  std::printf("residuals:\n");
  for (const auto& r : s.residuals)
    std::printf("  %-28s %.3e %s\n", r.name.c_str(), r.value, r.angular ? "rad" : "m");
  std::printf("converged: %s (%d iterations), closest joint to a limit: %.2f deg\n",
              s.converged ? "yes" : "NO", s.iterations, s.min_limit_distance * kRadToDeg);
  std::printf("max position residual: %.3e m\n", s.max_position_residual);
  std::printf("max orientation residual: %.3e rad\n", s.max_orientation_residual);
}

// Solves a scenario (a built-in name or a YAML file) and prints it; returns the solution.
PostureSolution solveAndPrint(const Model& m, const toro::posture::Scenario& sc) {
  std::printf("scenario: %s (%s)\n", sc.name.c_str(), sc.source.c_str());
  const toro::posture::PostureSolver solver(m);
  PostureSolution s = solver.solve(sc);
  printPosture(m, s.q);
  printResiduals(s);
  return s;
}

int runInfo(const std::string& urdf, const std::string& posture) {
  const Model m = toro::model::loadModelFromUrdfFile(urdf);
  std::printf("model: %s (%s)\n", m.name.c_str(), urdf.c_str());
  printJointLimits(m);
  std::printf("total mass: %.4f kg\n", m.total_mass);
  Eigen::VectorXd q;
  bool ok = true;
  if (posture == "zero") {
    q = toro::model::neutral(m);
    std::printf("posture: zero (base at the origin, all joints 0 clamped into their limits)\n");
    printPosture(m, q);
  } else {
    const auto sc = posture == "stand" ? toro::posture::standingScenario()
                                       : toro::core::loadConfig<toro::posture::Scenario>(posture);
    const PostureSolution s = solveAndPrint(m, sc);
    q = s.q;
    ok = s.converged;
  }
  std::printf("CoM height above the soles: %.4f m\n", toro::posture::comHeightAboveSoles(m, q));
  return ok ? 0 : 1;
}

int runIk(const std::string& urdf, const std::string& scenario_path) {
  const Model m = toro::model::loadModelFromUrdfFile(urdf);
  const auto sc = toro::core::loadConfig<toro::posture::Scenario>(scenario_path);
  const PostureSolution s = solveAndPrint(m, sc);
  std::printf("CoM height above the soles: %.4f m\n", toro::posture::comHeightAboveSoles(m, s.q));
  if (!s.converged) std::fprintf(stderr, "toro_model: IK did not converge for %s\n", scenario_path.c_str());
  return s.converged ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"toro_model: robot model facts and whole-body initial postures for toro-standup"};
  app.require_subcommand(1);

  std::string info_urdf, info_posture = "zero";
  CLI::App* info = app.add_subcommand("info", "joint table, mass, CoM and its height above the soles");
  info->add_option("urdf", info_urdf, "robot URDF")->required()->check(CLI::ExistingFile);
  info->add_option("--posture", info_posture, "zero | stand | <scenario.yaml>")
      ->check(CLI::IsMember({"zero", "stand"}) | CLI::ExistingFile);

  std::string ik_urdf, ik_scenario;
  CLI::App* ik = app.add_subcommand("ik", "solve a scenario's initial posture and print it");
  ik->add_option("urdf", ik_urdf, "robot URDF")->required()->check(CLI::ExistingFile);
  ik->add_option("scenario", ik_scenario, "scenario YAML")->required()->check(CLI::ExistingFile);

  CLI11_PARSE(app, argc, argv);
  try {
    if (*info) return runInfo(info_urdf, info_posture);
    return runIk(ik_urdf, ik_scenario);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "toro_model: error: %s\n", e.what());
    return 1;
  }
}
