#include "toro/dcm_planner/standup.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace toro::planning {

double switchAlpha(double b, double horizon) noexcept {
  if (!(b > 0.0) || !(horizon > 0.0) || !std::isfinite(b) || !std::isfinite(horizon)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double r = horizon / b;
  // -expm1(-r) = 1 - e^(-r) without cancellation for small r.
  return 1.0 - (-std::expm1(-r)) / r;
}

Vec3 dcmCutoff(double alpha, const Vec3& vrp, const Vec3& vrp_final) noexcept {
  // eq. (16)
  return {alpha * vrp.x + (1.0 - alpha) * vrp_final.x, alpha * vrp.y + (1.0 - alpha) * vrp_final.y,
          alpha * vrp.z + (1.0 - alpha) * vrp_final.z};
}

double switchCondition(double dcm_cutoff_x, double dcm_x, double vrp_final_x) noexcept {
  // eq. (17)
  return (dcm_cutoff_x - dcm_x) * (dcm_cutoff_x - vrp_final_x);
}

double pushAcceleration(double direction, double K, double K_t, double elapsed) noexcept {
  if (!(elapsed > 0.0)) return 0.0;
  // eq. (25)
  return direction * K * elapsed / (elapsed + K_t);
}

PendulumHeight pendulumHeight(double l, double x, double xd, double xdd) noexcept {
  PendulumHeight p;
  const double xc = std::clamp(x, -0.999 * l, 0.999 * l);
  // eq. (13)
  p.theta = std::asin(xc / l);
  const double s = std::sin(p.theta), c = std::cos(p.theta);
  const double thd = xd / (l * c);
  const double thdd = (xdd + l * s * thd * thd) / (l * c);
  // eq. (12)
  p.z = l * c;
  p.zd = -l * s * thd;
  p.zdd = -l * (s * thdd + c * thd * thd);
  return p;
}

double riseHeight(double dcm_z, double vrp_z, double alpha) noexcept {
  // eq. (18)
  return vrp_z + (dcm_z - vrp_z) / (1.0 - alpha);
}

void QuinticBlend::plan(double start_time, double T, double p0, double v0, double a0, double p1) noexcept {
  t0 = start_time;
  duration = T > 1e-6 ? T : 1e-6;
  const double d = p1 - p0, T2 = duration * duration;
  // p(τ) = c0 + c1 τ + ... + c5 τ^5, τ = t − t0, with p, ṗ, p̈ given at 0 and (p1, 0, 0) at T.
  c[0] = p0;
  c[1] = v0;
  c[2] = 0.5 * a0;
  // The 3x3 end-condition system solved for c3..c5 (rest at p1 at T).
  c[3] = (20.0 * d - 12.0 * v0 * duration - 3.0 * a0 * T2) / (2.0 * T2 * duration);
  c[4] = (-30.0 * d + 16.0 * v0 * duration + 3.0 * a0 * T2) / (2.0 * T2 * T2);
  c[5] = (12.0 * d - 6.0 * v0 * duration - a0 * T2) / (2.0 * T2 * T2 * duration);
}

void QuinticBlend::sample(double t, double& p, double& v, double& a) const noexcept {
  const double tau = std::clamp(t - t0, 0.0, duration);
  p = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
  v = c[1] + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])));
  a = 2.0 * c[2] + tau * (6.0 * c[3] + tau * (12.0 * c[4] + tau * 20.0 * c[5]));
  if (t - t0 >= duration) v = a = 0.0;  // at rest after the end (exact, not up to rounding)
}

int CamReferenceLaw::step(double dcm_x, double com_force_z, double dt) noexcept {
  const double edge = c_.x_cor - c_.x_off;
  const double ax = std::abs(dcm_x);
  if (ax >= edge) {
    region_ = 1;
    const double side = dcm_x >= 0.0 ? 1.0 : -1.0;
    tau_ = -(side * edge - dcm_x) * com_force_z;  // eq. (20)
  } else if (ax >= c_.x_th) {
    region_ = 2;
    tau_ = 0.0;
  } else {
    region_ = 3;
    const double tau_dot = -c_.kd * tau_ - c_.kp * l_;  // eq. (21)
    tau_ += dt * tau_dot;
  }
  l_ += dt * tau_;
  return region_;
}

}  // namespace toro::planning
