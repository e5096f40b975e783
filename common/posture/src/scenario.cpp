#include <toro/posture/scenario.hpp>

#include <cmath>

namespace toro::posture {
namespace {

using core::Param;
using core::Range;
namespace units = core::units;
using Named = std::vector<std::pair<std::string, double>>;

constexpr double kDegToRad = M_PI / 180.0;

Eigen::Vector3d vec3(const Param& p, core::Unit unit) {
  const auto a = p.numbers<3>(Range::any(), unit);
  return {a[0], a[1], a[2]};
}

// name -> value mapping (null: none), each value in `range` and converted by `unit`.
Named namedNumbers(const Param& p, Range range, core::Unit unit) {
  Named out;
  if (p.isNull()) return out;
  for (const auto& [name, v] : p.entries()) out.emplace_back(name, v.number(range, unit));
  return out;
}

// Adds `entries` to `out`, refusing a joint set twice (directly or through a symmetric entry).
void mergeUnique(const Param& at, Named& out, const Named& entries) {
  for (const auto& e : entries) {
    for (const auto& o : out) {
      if (o.first == e.first) at.fail("joint '" + e.first + "' is given twice");
    }
    out.push_back(e);
  }
}

Named bothSides(const Named& in) {
  Named out;
  for (const auto& [name, v] : in) {
    out.emplace_back("r_" + name, v);
    out.emplace_back("l_" + name, v);
  }
  return out;
}

// An optional section: absent or null counts as not given.
bool given(const Param& p) {
  return p && !p.isNull();
}

}  // namespace

Scenario Scenario::fromParams(const core::Param& root) {
  root.allowOnly({"name", "feet", "com", "hands", "nominal", "solver"});

  Scenario s;
  s.source = root.file();
  s.name = root.at("name").nonEmptyText();

  const Param feet = root.at("feet");
  if (!feet.isList() || feet.items().empty()) feet.fail("expected a non-empty sequence of feet");
  for (const Param& foot : feet.items()) {
    foot.allowOnly({"frame", "position", "yaw_deg"});
    FootTarget f;
    f.frame = foot.at("frame").nonEmptyText();
    f.position = vec3(foot.at("position"), units::kMeter);
    f.yaw = foot.find("yaw_deg").numberOr(f.yaw, Range::any(), units::kDegree);
    s.feet.push_back(f);
  }

  const Param com = root.at("com");
  com.allowOnly({"position", "axes"});
  s.com = vec3(com.at("position"), units::kMeter);
  if (const Param axes = com.find("axes")) {
    if (!axes.isList() || axes.items().empty()) axes.fail("expected a non-empty list of x, y, z");
    s.com_axes = {false, false, false};
    for (const Param& a : axes.items()) {
      const int idx = a.choice<int>({{"x", 0}, {"y", 1}, {"z", 2}});
      if (s.com_axes[idx]) axes.fail("axis '" + a.text() + "' listed twice");
      s.com_axes[idx] = true;
    }
  }

  // hands (optional: standing has none)
  if (const Param hands = root.find("hands"); given(hands)) {
    if (!hands.isList()) hands.fail("expected a sequence of point contacts");
    for (const Param& hand : hands.items()) {
      hand.allowOnly({"frame", "position"});
      PointTarget h;
      h.frame = hand.at("frame").nonEmptyText();
      h.position = vec3(hand.at("position"), units::kMeter);
      s.hands.push_back(h);
    }
  }

  // nominal posture (optional)
  if (const Param nom = root.find("nominal"); given(nom)) {
    nom.allowOnly({"base_rpy_deg", "base_orientation_weight", "joints_deg", "symmetric_joints_deg", "weights",
                   "symmetric_weights"});
    if (const Param rpy = nom.find("base_rpy_deg")) s.nominal_base_rpy = vec3(rpy, units::kDegree);
    s.base_orientation_weight = nom.find("base_orientation_weight")
                                    .numberOr(s.base_orientation_weight, Range::above(0.0), units::kRatio);
    const Range any = Range::any(), positive = Range::above(0.0);
    if (const Param j = nom.find("joints_deg"))
      mergeUnique(j, s.nominal_joints, namedNumbers(j, any, units::kDegree));
    if (const Param j = nom.find("symmetric_joints_deg"))
      mergeUnique(j, s.nominal_joints, bothSides(namedNumbers(j, any, units::kDegree)));
    if (const Param w = nom.find("weights"))
      mergeUnique(w, s.joint_weights, namedNumbers(w, positive, units::kRatio));
    if (const Param w = nom.find("symmetric_weights"))
      mergeUnique(w, s.joint_weights, bothSides(namedNumbers(w, positive, units::kRatio)));
  }

  // solver settings (optional)
  if (const Param sol = root.find("solver"); given(sol)) {
    sol.allowOnly({"max_iterations", "tolerance", "limit_margin", "damping"});
    s.solver.max_iterations =
        static_cast<int>(sol.find("max_iterations").integerOr(s.solver.max_iterations, 1, 100000));
    s.solver.tolerance = sol.find("tolerance").numberOr(s.solver.tolerance, Range::above(0.0));
    s.solver.limit_margin =
        sol.find("limit_margin").numberOr(s.solver.limit_margin, Range::closed(0.0, 0.1), units::kRadian);
    s.solver.damping = sol.find("damping").numberOr(s.solver.damping, Range::atLeast(0.0));
  }
  return s;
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
