// CoM observer eq. (23)-(24) and the DCM/VRP definitions of §II-D.
#include <gtest/gtest.h>

#include <cmath>

#include "toro/state_estimator/com_observer.hpp"

namespace toro::estimation {
namespace {

constexpr double kT = 0.001;
constexpr double kKd = 25.0, kKp = 10.0;  // the paper's gains (§IV-A)

// Ticks until the error falls below e^-1 of its initial value, as a time [s].
template <class ErrorFn>
double timeToOneOverE(CoMObserver& obs, const Eigen::Vector3d& x_meas, const Eigen::Vector3d& xd_meas,
                      ErrorFn error) {
  const double e0 = error(obs);
  for (int k = 1; k < 100000; ++k) {
    obs.update(x_meas, xd_meas, Eigen::Vector3d::Zero(), kT);
    if (error(obs) <= e0 * std::exp(-1.0)) return k * kT;
  }
  return INFINITY;
}

TEST(StateEstimatorObserver, VelocityStepConvergesWithTimeConstantOneOverKd) {
  CoMObserver obs(kKd, kKp);
  obs.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d step(0.1, -0.2, 0.05);
  const double tau = timeToOneOverE(obs, Eigen::Vector3d::Zero(), step,
                                    [&](const CoMObserver& o) { return (o.velocity() - step).norm(); });
  EXPECT_NEAR(tau, 1.0 / kKd, 2 * kT);
}

TEST(StateEstimatorObserver, PositionStepConvergesWithTimeConstantOneOverKp) {
  CoMObserver obs(kKd, kKp);
  obs.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d step(0.01, 0.0, -0.02);
  const double tau = timeToOneOverE(obs, step, Eigen::Vector3d::Zero(),
                                    [&](const CoMObserver& o) { return (o.position() - step).norm(); });
  EXPECT_NEAR(tau, 1.0 / kKp, 2 * kT);
  EXPECT_LT(obs.velocity().norm(), 1e-15);  // a position step alone does not excite eq. (23)
}

TEST(StateEstimatorObserver, AccelerationFeedforwardRemovesTheRampLag) {
  const Eigen::Vector3d a(2.0, 0.0, -1.0);
  for (const bool feedforward : {false, true}) {
    CoMObserver obs(kKd, kKp);
    obs.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    for (int k = 1; k <= 2000; ++k) {
      const double t = k * kT;
      obs.update(0.5 * a * t * t, a * t, feedforward ? a : Eigen::Vector3d::Zero(), kT);
    }
    const double lag = (a * 2.0 - obs.velocity()).norm();
    if (feedforward) {
      // e_ss = a T: the discretisation residue only (derived in the observer's doc).
      EXPECT_NEAR(lag, a.norm() * kT, 1e-3 * a.norm() * kT);
      EXPECT_EQ(obs.acceleration(), a);
    } else {
      // A first-order low-pass of a ramp lags by a / K_d (up to the O(T) discretisation).
      EXPECT_NEAR(lag, a.norm() / kKd, 0.03 * a.norm() / kKd);
    }
  }
}

TEST(StateEstimatorObserver, ResetSetsTheState) {
  CoMObserver obs(kKd, kKp);
  obs.update(Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones(), kT);
  obs.reset(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(obs.position(), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(obs.velocity(), Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(obs.acceleration(), Eigen::Vector3d::Zero());
}

TEST(StateEstimatorDcm, DcmAndVrpDefinitions) {
  const double dz = 0.9, g = 9.81;
  const double b = dcmTimeConstant(dz, g);
  EXPECT_NEAR(b * b * g, dz, 1e-12);
  EXPECT_GT(b, 0.0);
  const Eigen::Vector3d x(0.2, -0.01, 0.9), xd(-0.4, 0.02, 0.1), xdd(-3.0, 0.0, 1.0);
  const Eigen::Vector3d xi = divergentComponentOfMotion(x, xd, b);
  const Eigen::Vector3d v = virtualRepellentPoint(x, xdd, b);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(xi[i], x[i] + b * xd[i], 1e-15);
    EXPECT_NEAR(v[i], x[i] - dz / g * xdd[i], 1e-15);
  }
  // The DCM dynamics ξ̇ = (ξ - v)/b hold for any CoM motion (that is what makes ξ "divergent"):
  // ξ̇ = ẋ + b ẍ and (ξ - v)/b = ẋ + b ẍ.
  const Eigen::Vector3d xi_dot = xd + b * xdd;
  EXPECT_LT((xi_dot - (xi - v) / b).norm(), 1e-12);
}

}  // namespace
}  // namespace toro::estimation
