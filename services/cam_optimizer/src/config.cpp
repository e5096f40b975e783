// Strict YAML reader of the cam_optimizer configuration (see toro/cam_optimizer/config.hpp).
#include "toro/cam_optimizer/config.hpp"

namespace toro::cam {
namespace {

using core::Param;
using core::Range;
namespace units = core::units;

}  // namespace

OptimizerConfig OptimizerConfig::fromParams(const core::Param& top) {
  top.allowOnly({"version", "enabled", "kp", "weights", "limits", "dt", "jacobian_regularization",
                 "qp_max_iterations", "standing_hand_back_time"});
  OptimizerConfig c;
  c.source = top.file();
  top.at("version").integer(1, 1);
  c.enabled = top.at("enabled").boolean();

  const Param kp = top.at("kp");
  kp.allowOnly({"waist", "arms"});
  c.kp_waist = kp.at("waist").number(Range::closed(0.0, 1e3), units::kPerSecond);
  c.kp_arms = kp.at("arms").number(Range::closed(0.0, 1e3), units::kPerSecond);

  const Param w = top.at("weights");
  w.allowOnly({"waist", "arms", "rate", "cam_double_support"});
  c.weight_waist = w.at("waist").number(Range::openClosed(0.0, 1e6), units::kRatio);
  c.weight_arms = w.at("arms").number(Range::openClosed(0.0, 1e6), units::kRatio);
  c.weight_rate = w.at("rate").number(Range::closed(0.0, 1e6), units::kRatio);
  c.cam_weight_double_support =
      w.at("cam_double_support").number(Range::closed(0.0, 1e6), core::Unit{"(kg m^2/s)^-2"});

  const Param lim = top.at("limits");
  lim.allowOnly({"waist_angular_velocity", "arm_velocity_fraction"});
  c.waist_angular_velocity_limit =
      lim.at("waist_angular_velocity").number(Range::openClosed(0.0, 20.0), core::Unit{"rad/s"});
  c.arm_velocity_fraction =
      lim.at("arm_velocity_fraction").number(Range::openClosed(0.0, 1.0), units::kRatio);

  const Param dt = top.at("dt");
  dt.allowOnly({"min", "max"});
  c.dt_min = dt.at("min").number(Range::openClosed(0.0, 1.0), units::kSecond);
  c.dt_max = dt.at("max").number(Range::openClosed(0.0, 1.0), units::kSecond);
  if (c.dt_max < c.dt_min) dt.at("max").fail("must not be smaller than dt.min");

  c.jacobian_regularization =
      top.at("jacobian_regularization").number(Range::openClosed(0.0, 1e-3), units::kRatio);
  c.qp_max_iterations = static_cast<int>(top.at("qp_max_iterations").integer(1, 10000));
  c.standing_hand_back_time =
      top.at("standing_hand_back_time").number(Range::openClosed(0.0, 10.0), units::kSecond);
  return c;
}

}  // namespace toro::cam
