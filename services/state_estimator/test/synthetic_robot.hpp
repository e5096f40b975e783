#pragma once
// Synthetic sensor data for the estimator tests and benchmark, generated with toro_model: the robot in
// the project's standing posture (toro_posture), its base moved along a prescribed trajectory while both
// legs are solved (Newton IK) so that the soles stay on their targets; joint velocities keep the soles
// still. Sensors are exact (no noise): IMU orientation, ω in IMU axes, specific force R^T (p̈ - g).
#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "toro/model/model.hpp"
#include "toro/state_estimator/estimator.hpp"

namespace toro::estimation::testing {

/// Base trajectory sample: position, velocity, acceleration of the base origin (world) and a pitch
/// rotation applied on top of the standing orientation: R = Ry(pitch) R_0, ω = pitch_rate e_y.
struct BaseMotion {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), pd = Eigen::Vector3d::Zero(), pdd = Eigen::Vector3d::Zero();
  double pitch = 0, pitch_rate = 0;
};

class SyntheticRobot {
 public:
  /// Solves the standing posture. Throws std::runtime_error if it does not converge.
  explicit SyntheticRobot(const model::Model& model);

  /// The standing posture (nq) and its base position (world {I}).
  const Eigen::VectorXd& standingQ() const noexcept { return q_stand_; }
  Eigen::Vector3d standingBasePosition() const { return q_stand_.head<3>(); }
  /// World pose of sole i (0 right, 1 left) the legs are solved for; defaults to the standing posture's.
  Eigen::Isometry3d& soleTarget(int i) { return sole_target_[static_cast<std::size_t>(i)]; }
  /// World twist (linear velocity of the sole origin; angular velocity) of sole target i (default 0).
  Eigen::Matrix<double, 6, 1>& soleTwist(int i) { return sole_twist_[static_cast<std::size_t>(i)]; }
  /// Sole-frame centre of pressure of sole i used for the sensor torques (default: the sole centre).
  Eigen::Vector2d& soleCop(int i) { return sole_cop_[static_cast<std::size_t>(i)]; }
  /// Whether leg i is solved to keep its sole on the target (true) or keeps its joints (false).
  void setLegTracked(int i, bool tracked) { tracked_[static_cast<std::size_t>(i)] = tracked; }

  /// Sets the state for this base motion. Throws std::runtime_error if a leg's IK fails.
  void set(const BaseMotion& m);
  /// Yaws the whole robot about the world z axis through the origin (applied after set()).
  void yawWhole(double yaw);

  const Eigen::VectorXd& q() const noexcept { return q_; }
  const Eigen::VectorXd& v() const noexcept { return v_; }
  /// Sensors at `time` with the given normal forces (contact frame z) [N]; hands 0 unless given. The sole
  /// torques put each sole's centre of pressure at soleCop(i).
  SensorFrame sensors(double time, const std::array<double, 4>& normal_force) const;
  TruthFrame truth() const;
  Eigen::Vector3d com() const;
  Eigen::Vector3d comVelocity() const;
  Eigen::Vector3d solePosition(int i) const;
  const model::Model& model() const noexcept { return model_; }

 private:
  const model::Model& model_;
  mutable model::Data data_;
  Eigen::VectorXd q_stand_, q_, v_;
  Eigen::Vector3d pdd_ = Eigen::Vector3d::Zero();
  std::array<Eigen::Isometry3d, 2> sole_target_;
  std::array<bool, 2> tracked_{true, true};
  std::array<Eigen::Matrix<double, 6, 1>, 2> sole_twist_{Eigen::Matrix<double, 6, 1>::Zero(),
                                                         Eigen::Matrix<double, 6, 1>::Zero()};
  std::array<Eigen::Vector2d, 2> sole_cop_{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  int sole_frame_[2];
};

/// Total normal force of a robot standing still, split between the two soles [N].
inline std::array<double, 4> standingForces(const model::Model& m) {
  const double half = 0.5 * m.total_mass * 9.81;
  return {half, half, 0.0, 0.0};
}

}  // namespace toro::estimation::testing
