#pragma once
// The stand-up's equations (Zambella et al., RA-L 2023, §III, §IV-A) as free functions and two small
// stateful laws, so that each can be tested on its own. Knows nothing of DDS, of the phase machine or of
// the robot model. Every function here is real-time safe: no allocation, no exceptions, O(1).
//
// Frame: the inertial frame {I} of the paper (origin in the middle of the feet on the ground, z up, x
// toward the wall / away from the chair back). Units SI.
#include "toro/core/types.hpp"

namespace toro::planning {

inline constexpr double kGravity = 9.81;  // [m/s^2], the estimator's g (b = sqrt(dz / g))

/// α of the switch condition: with the VRP moving linearly from v_0 to v_f in T̄ and the DCM at rest on
/// v_f at the end, the DCM at the start is ξ_0 = α v_0 + (1 − α) v_f (eq. (15)), with
///   α = 1 − (b / T̄)(1 − e^(−T̄/b)).
/// Derivation: ξ̇ = (ξ − v)/b has the solution ξ(T̄) = e^(T̄/b) ξ_0 − (1/b)∫₀^T̄ e^((T̄−s)/b) v(s) ds;
/// setting ξ(T̄) = v_f with v(s) = v_0 + (v_f − v_0) s/T̄ and solving for ξ_0 gives the line above.
/// b > 0 [s] (DCM time constant), horizon T̄ > 0 [s]; returns α ∈ (0, 1). NaN for invalid arguments.
double switchAlpha(double b, double horizon) noexcept;

/// eq. (16): ξ_cutoff = α v + (1 − α) v_f, the DCM from which v_f is reached in T̄ from the VRP v.
Vec3 dcmCutoff(double alpha, const Vec3& vrp, const Vec3& vrp_final) noexcept;

/// eq. (17): (ξ_cutoff^x − ξ^x)(ξ_cutoff^x − v_f^x). The push ends when it is > 0 (the DCM and v_f on
/// the same side of ξ_cutoff: the DCM already runs to v_f within T̄).
double switchCondition(double dcm_cutoff_x, double dcm_x, double vrp_final_x) noexcept;

/// eq. (25): ẍ_c^ref(t) = −sign(x_c0) K (t − t0) / (t − t0 + K_t), the smoothed constant push eq. (11).
/// `direction` = −sign(x_c0) ∈ {−1, 0, 1}; `elapsed` = t − t0 [s] (≤ 0 gives 0); K [m/s^2] > 0,
/// K_t [s] > 0.
double pushAcceleration(double direction, double K, double K_t, double elapsed) noexcept;

/// CoM height reference of the push phase from the inverted pendulum of Fig. 3(a), eq. (12)-(13):
/// θ_c = asin(x/l), z = l cos θ_c, ż = −l sin θ_c θ̇_c, z̈ = −l (sin θ_c θ̈_c + cos θ_c θ̇_c²), with
/// θ̇_c, θ̈_c from differentiating eq. (13): θ̇ = ẋ / (l cos θ), θ̈ = (ẍ + l sin θ θ̇²) / (l cos θ).
/// x, ẋ, ẍ: the CoM's horizontal offset from the pivot and its rates; l > 0 the pendulum length fixed at
/// t0. |x| is clamped to 0.999 l (the pendulum horizontal is not a posture to stand up from).
struct PendulumHeight {
  double theta = 0, z = 0, zd = 0, zdd = 0;  // [rad], [m], [m/s], [m/s^2]
};
PendulumHeight pendulumHeight(double l, double x, double xd, double xdd) noexcept;

/// eq. (18): z_f = v_f^z = v_0^z + (ξ_0^z − v_0^z) / (1 − α), the final CoM height from the DCM and VRP
/// at the start of the rising phase. α ∈ (0, 1).
double riseHeight(double dcm_z, double vrp_z, double alpha) noexcept;

/// Quintic from (p0, v0, a0) at t0 to (p1, 0, 0) at t0 + T, one axis: matches the state the previous
/// phase left (so no reference, hence no torque, jumps) and arrives at rest. Held at p1 after T.
struct QuinticBlend {
  double t0 = 0, duration = 1;  // [s], duration > 0
  double c[6] = {0, 0, 0, 0, 0, 0};
  void plan(double start_time, double T, double p0, double v0, double a0, double p1) noexcept;
  /// Position, velocity, acceleration at time t (clamped to [t0, t0 + T]).
  void sample(double t, double& p, double& v, double& a) const noexcept;
};

/// The CAM reference law of the rising phase, §III-D, eq. (20)-(21), about y (x and z are zero):
///   region 1, |ξ^x| ≥ x_cor − x_off (DCM outside the reduced support):
///       τ_y = −(sign(ξ^x)(x_cor − x_off) − ξ^x) w_c^z          eq. (20)
///     (eq. (20) as printed is the ξ^x > 0 side; the sign(ξ^x) makes the law push the DCM back inside from
///     either side: τ_y > 0 lowers the CoM's x force, see the README);
///   region 2, x_th ≤ |ξ^x| < x_cor − x_off: τ_y = 0 (l_c,y held);
///   region 3, |ξ^x| < x_th: τ̇_y = −K_d^l τ_y − K_p^l l_c,y       eq. (21), τ_y by Euler;
/// and in every region l_c,y^ref += T τ_y (Euler). Real-time safe.
struct CamLawConfig {
  double x_cor = 0.095;  // [m] half the sole length
  double x_off = 0.02;   // [m]
  double x_th = 0.05;    // [m], < x_cor − x_off
  double kd = 20.0;      // K_d^l [1/s]
  double kp = 100.0;     // K_p^l [1/s^2]
};
class CamReferenceLaw {
 public:
  explicit CamReferenceLaw(const CamLawConfig& c = {}) noexcept : c_(c) {}
  void reset() noexcept { tau_ = l_ = 0.0, region_ = 0; }
  /// One tick: dcm_x = ξ^x [m], com_force_z = w_c^z [N] (the CoM force achieved by the wbc's QP),
  /// dt [s] > 0. Returns the region (1, 2, 3) used.
  int step(double dcm_x, double com_force_z, double dt) noexcept;
  double torque() const noexcept { return tau_; }  // τ_y^ref [N m]
  double momentum() const noexcept { return l_; }  // l_c,y^ref [kg m^2/s]
  int region() const noexcept { return region_; }  // 0 before the first step
  const CamLawConfig& config() const noexcept { return c_; }

 private:
  CamLawConfig c_;
  double tau_ = 0, l_ = 0;
  int region_ = 0;
};

}  // namespace toro::planning
