#pragma once
// The CoM observer of the paper (Zambella et al., RA-L 2023, §IV-A eq. (23)-(24)) and the 3D-DCM / VRP of
// §II-D. Knows nothing of DDS. All functions real-time safe (no allocation, no exceptions).
#include <Eigen/Core>

namespace toro::estimation {

/// b = sqrt(dz / g) [s]: time constant of the 3D-DCM (§II-D).
/// dz: average CoM height above the ground [m] (> 0); g: gravity magnitude [m/s^2] (> 0).
double dcmTimeConstant(double dz, double g) noexcept;
/// 3D-DCM xi = x_c + b xdot_c (§II-D). x_c (3) [m], xd_c (3) [m/s], b [s]. Returns (3) [m].
Eigen::Vector3d divergentComponentOfMotion(const Eigen::Vector3d& x_c, const Eigen::Vector3d& xd_c,
                                           double b) noexcept;
/// VRP v = x_c - b^2 xddot_c (§II-D). x_c (3) [m], xdd_c (3) [m/s^2], b [s]. Returns (3) [m].
Eigen::Vector3d virtualRepellentPoint(const Eigen::Vector3d& x_c, const Eigen::Vector3d& xdd_c,
                                      double b) noexcept;

/// CoM observer eq. (23)-(24): fuses the CoM acceleration expected from the whole-body controller's
/// contact wrenches with the measured (kinematic) CoM position and velocity. With T the step,
///   xd_t = xd_{t-T} + T (xdd_t + K_d (xd^meas_t - xd_{t-T}))        eq. (23)
///   x_t  = x_{t-T}  + T (xd_t  + K_p (x^meas_t  - x_{t-T}))          eq. (24)
/// i.e. semi-implicit Euler: eq. (24) uses the velocity just updated by eq. (23). Without an acceleration
/// estimate (no controller yet) xdd_t = 0 and the observer is a pair of first-order low-passes with time
/// constants 1/K_d (velocity) and 1/K_p (position).
class CoMObserver {
 public:
  /// kd = K_d [1/s] > 0, kp = K_p [1/s] > 0.
  CoMObserver(double kd, double kp) noexcept : kd_(kd), kp_(kp) {}

  /// Starts the observer at a state: x (3) [m], xd (3) [m/s]; the acceleration is set to zero.
  void reset(const Eigen::Vector3d& x, const Eigen::Vector3d& xd) noexcept;
  /// One step of eq. (23)-(24). x_meas (3) [m], xd_meas (3) [m/s], xdd_est (3) [m/s^2] the estimated CoM
  /// acceleration (w_c / m), dt = T [s] > 0.
  void update(const Eigen::Vector3d& x_meas, const Eigen::Vector3d& xd_meas, const Eigen::Vector3d& xdd_est,
              double dt) noexcept;

  const Eigen::Vector3d& position() const noexcept { return x_; }
  const Eigen::Vector3d& velocity() const noexcept { return xd_; }
  const Eigen::Vector3d& acceleration() const noexcept { return xdd_; }
  double kd() const noexcept { return kd_; }
  double kp() const noexcept { return kp_; }

 private:
  double kd_, kp_;
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero(), xd_ = Eigen::Vector3d::Zero(), xdd_ = Eigen::Vector3d::Zero();
};

}  // namespace toro::estimation
