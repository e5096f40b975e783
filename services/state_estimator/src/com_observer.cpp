#include "toro/state_estimator/com_observer.hpp"

#include <cmath>

namespace toro::estimation {

double dcmTimeConstant(double dz, double g) noexcept {
  return std::sqrt(dz / g);
}

Eigen::Vector3d divergentComponentOfMotion(const Eigen::Vector3d& x_c, const Eigen::Vector3d& xd_c,
                                           double b) noexcept {
  return x_c + b * xd_c;
}

Eigen::Vector3d virtualRepellentPoint(const Eigen::Vector3d& x_c, const Eigen::Vector3d& xdd_c,
                                      double b) noexcept {
  return x_c - b * b * xdd_c;
}

void CoMObserver::reset(const Eigen::Vector3d& x, const Eigen::Vector3d& xd) noexcept {
  x_ = x;
  xd_ = xd;
  xdd_.setZero();
}

void CoMObserver::update(const Eigen::Vector3d& x_meas, const Eigen::Vector3d& xd_meas,
                         const Eigen::Vector3d& xdd_est, double dt) noexcept {
  xdd_ = xdd_est;
  xd_ += dt * (xdd_est + kd_ * (xd_meas - xd_));  // eq. (23)
  x_ += dt * (xd_ + kp_ * (x_meas - x_));         // eq. (24)
}

}  // namespace toro::estimation
