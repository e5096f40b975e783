// toro_sim_world: the Bullet simulation of the robot in its scene, behind toro::sim::Plant.
//
// Physics: btMultiBodyDynamicsWorld + btMultiBodyConstraintSolver, double precision (bullet-float64),
// the btMultiBody from toro_sim_multibody (link damping 0, no sleeping, no velocity clamp), joint limits
// as btMultiBodyJointLimitConstraint, one btMultiBodyLinkCollider per body with the URDF collision
// primitives. One step() = PhysicsConfig::substeps physics steps; before EVERY physics step the motor
// torques (clamped to the URDF effort limits), the joint friction (viscous + tanh Coulomb, from the
// current joint velocity) and the active push are applied again (Bullet clears forces after a step).
//
// Sensors (SensorReadout, computed at the end of step(), copied by read()):
//   joint_position/velocity  Bullet's joint coordinates (+ white noise)
//   joint_torque             the applied motor torque (the clamped command, without friction) + noise
//   imu_orientation          orientation of the `imu` frame in the world (+ small-angle noise)
//   imu_angular_velocity     ω of the imu frame in imu axes + bias + noise
//   imu_linear_acceleration  specific force R^T (a - g) in imu axes, a = backward difference of the imu
//                            point's world velocity over the control period; + bias + noise
//   contact_wrench[c]        wrench of the environment on the contact's collider (sole box / hand
//                            sphere), in the contact frame (r_sole, l_sole, r_hand_contact,
//                            l_hand_contact), torque about the frame origin: the sum over the substeps
//                            of the contact impulses (normal + both friction directions) divided by the
//                            control period (+ noise). Robot self-contacts are not counted.
//   in_contact[c]            normal force (along the contact normals) above contact_force_threshold
// GroundTruthReadout: exact base pose/twist (world), CoM and CoM velocity (toro_model on the true q, v),
// contact wrenches in world axes about the contact frame origin, the push force being applied.
#pragma once

#include <array>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "toro/model/model.hpp"
#include "toro/sim/plant.hpp"
#include "toro/sim/world_config.hpp"

namespace toro::sim {

// Where the scene objects ended up (computed from the solved posture at construction).
struct ScenePlacement {
  bool has_wall = false;
  double wall_x = 0.0;  // [m] wall face
  bool has_chair = false;
  double seat_top = 0.0;                // [m]
  std::array<double, 2> armrest_top{};  // [m] right, left
  std::array<Eigen::Vector2d, 2> armrest_xy{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  double min_clearance = 0.0;  // [m] smallest signed distance robot-scene at spawn (< 0: penetration)
};

class BulletWorldPlant : public Plant {
 public:
  ~BulletWorldPlant() override;

  // ---- extra, not real-time unless stated (tests, tools, the bridge) ----
  virtual const toro::model::Model& model() const noexcept = 0;
  // True state q (nq), v (nv) in toro_model's convention. Real-time safe.
  virtual void state(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const noexcept = 0;
  // The configuration the robot spawned in (IK solution moved onto the floor).
  virtual const Eigen::VectorXd& initialConfiguration() const noexcept = 0;
  virtual const ScenePlacement& placement() const noexcept = 0;
  // Index of a contact (kContactNames order) or -1.
  static int contactIndex(const std::string& name);
};

// Builds the world: loads the URDF, solves the scenario's initial posture (toro_posture IK), places the
// robot and the scene, checks nothing interpenetrates. Throws WorldConfigError (naming the scenario
// file) on any problem: IK not converged, penetration at spawn, bad URDF (the model's message).
std::unique_ptr<BulletWorldPlant> makeBulletWorldPlant(const ScenarioConfig& scenario,
                                                       const PhysicsConfig& physics);

}  // namespace toro::sim
