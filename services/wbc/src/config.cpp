#include "toro/wbc/config.hpp"

#include <algorithm>

namespace toro::wbc {
namespace {

using core::Param;
using core::Range;
using core::Unit;
namespace units = core::units;

template <int N>
Eigen::Matrix<double, N, 1> vec(const Param& p, Range range, Unit unit) {
  const auto a = p.numbers<N>(range, unit);
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = a[static_cast<std::size_t>(i)];
  return v;
}

// A gain vector: every entry >= 0.
template <int N>
Eigen::Matrix<double, N, 1> gains(const Param& p, Unit unit) {
  return vec<N>(p, Range::atLeast(0.0), unit);
}

FootContactConfig readFeet(const Param& node) {
  node.allowOnly({"friction", "min_normal_force", "max_normal_force", "sole_length", "sole_width",
                  "cop_margin", "yaw_torque_coefficient"});
  FootContactConfig f;
  f.friction = node.at("friction").number(Range::openClosed(0.0, 10.0), units::kRatio);
  f.min_normal_force = node.at("min_normal_force").number(Range::atLeast(0.0), units::kNewton);
  f.max_normal_force = node.at("max_normal_force").number(Range::above(f.min_normal_force), units::kNewton);
  f.sole_length = node.at("sole_length").number(Range::openClosed(0.0, 1.0), units::kMeter);
  f.sole_width = node.at("sole_width").number(Range::openClosed(0.0, 1.0), units::kMeter);
  f.cop_margin = node.at("cop_margin").number(Range::atLeast(0.0), units::kMeter);
  if (2.0 * f.cop_margin >= std::min(f.sole_length, f.sole_width)) {
    node.at("cop_margin").fail("leaves no admissible CoP region inside the sole");
  }
  f.yaw_torque_coefficient = node.at("yaw_torque_coefficient").number(Range::atLeast(0.0), units::kMeter);
  return f;
}

HandContactConfig readHand(const Param& node) {
  node.allowOnly({"friction", "min_normal_force", "max_normal_force", "normal"});
  HandContactConfig h;
  h.friction = node.at("friction").number(Range::openClosed(0.0, 10.0), units::kRatio);
  h.min_normal_force = node.at("min_normal_force").number(Range::atLeast(0.0), units::kNewton);
  h.max_normal_force = node.at("max_normal_force").number(Range::above(h.min_normal_force), units::kNewton);
  const Eigen::Vector3d n = vec<3>(node.at("normal"), Range::any(), units::kNone);
  if (n.norm() < 1e-6) node.at("normal").fail("must be a non-zero vector");
  h.normal = n.normalized();
  return h;
}

// An impedance section: stiffness and damping vectors.
void readImpedance(const Param& node, Unit stiffness_unit, Unit damping_unit, Eigen::Vector3d& stiffness,
                   Eigen::Vector3d& damping) {
  node.allowOnly({"stiffness", "damping"});
  stiffness = gains<3>(node.at("stiffness"), stiffness_unit);
  damping = gains<3>(node.at("damping"), damping_unit);
}

}  // namespace

WbcConfig WbcConfig::fromParams(const core::Param& root) {
  root.allowOnly({"control_period", "torque_limit_fraction", "com_impedance", "waist_impedance",
                  "feedforward", "qp", "contacts", "joint_impedance", "safe_damping"});
  constexpr Unit kJointStiffness{"N m/rad"}, kJointDamping{"N m s/rad"};
  WbcConfig c;
  c.source = root.file();
  c.control_period = root.at("control_period").number(Range::openClosed(0.0, 1.0), units::kSecond);
  c.torque_limit_fraction =
      root.at("torque_limit_fraction").number(Range::openClosed(0.0, 1.0), units::kRatio);

  readImpedance(root.at("com_impedance"), Unit{"N/m"}, Unit{"N s/m"}, c.com_stiffness, c.com_damping);
  readImpedance(root.at("waist_impedance"), kJointStiffness, kJointDamping, c.waist_stiffness,
                c.waist_damping);

  c.feedforward =
      root.at("feedforward")
          .choice<FeedforwardMode>({{"full", FeedforwardMode::kFull}, {"linear", FeedforwardMode::kLinear}});

  const Param qp = root.at("qp");
  qp.allowOnly({"wrench_weights", "regularization", "even_split_weight", "squeeze_weight", "max_iterations",
                "max_fallback_ticks"});
  c.wrench_weights = gains<6>(qp.at("wrench_weights"), units::kRatio);
  if (c.wrench_weights.minCoeff() <= 0.0) qp.at("wrench_weights").fail("every weight must be > 0");
  c.regularization = qp.at("regularization").number(Range::above(0.0), units::kRatio);
  c.even_split_weight = qp.find("even_split_weight").numberOr(0.0, Range::atLeast(0.0), units::kRatio);
  c.squeeze_weight = qp.find("squeeze_weight").numberOr(0.0, Range::atLeast(0.0), units::kRatio);
  c.max_iterations = static_cast<int>(qp.at("max_iterations").integer(1, 100000));
  c.max_fallback_ticks = static_cast<int>(qp.at("max_fallback_ticks").integer(0, 100000));

  const Param contacts = root.at("contacts");
  contacts.allowOnly({"ramp_time", "feet", "r_hand", "l_hand"});
  c.contact_ramp_time = contacts.at("ramp_time").number(Range::openClosed(0.0, 60.0), units::kSecond);
  c.feet = readFeet(contacts.at("feet"));
  c.hands[0] = readHand(contacts.at("r_hand"));
  c.hands[1] = readHand(contacts.at("l_hand"));

  const Param ji = root.at("joint_impedance");
  ji.allowOnly({"stiffness", "damping", "joints"});
  c.joint_stiffness_default = ji.at("stiffness").number(Range::atLeast(0.0), kJointStiffness);
  c.joint_damping_default = ji.at("damping").number(Range::atLeast(0.0), kJointDamping);
  if (const Param joints = ji.find("joints")) {
    for (const auto& [name, j] : joints.entries()) {
      j.allowOnly({"stiffness", "damping"});
      const double k = j.at("stiffness").number(Range::atLeast(0.0), kJointStiffness);
      const double d = j.at("damping").number(Range::atLeast(0.0), kJointDamping);
      c.joint_overrides.emplace_back(name, Eigen::Vector2d(k, d));
    }
  }

  const Param sd = root.at("safe_damping");
  sd.allowOnly({"default", "joints"});
  c.safe_damping_default = sd.at("default").number(Range::above(0.0), kJointDamping);
  if (const Param joints = sd.find("joints")) {
    for (const auto& [name, j] : joints.entries())
      c.safe_damping_overrides.emplace_back(name, j.number(Range::above(0.0), kJointDamping));
  }
  return c;
}

}  // namespace toro::wbc
