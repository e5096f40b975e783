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
#include <optional>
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
  // The simulated robot's model (the URDF's, with WorldOverrides::mass_scale / com_offset applied).
  virtual const toro::model::Model& model() const noexcept = 0;
  // True state q (nq), v (nv) in toro_model's convention. Real-time safe.
  virtual void state(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const noexcept = 0;
  // The configuration the robot spawned in (IK solution moved onto the floor).
  virtual const Eigen::VectorXd& initialConfiguration() const noexcept = 0;
  virtual const ScenePlacement& placement() const noexcept = 0;
  // Index of a contact (kContactNames order) or -1.
  static int contactIndex(const std::string& name);
};

// Variations of the simulated world on top of the scenario and physics files, for campaigns (sim_bridge
// `--set start_com_dx= mass_scale= com_offset= friction= sensor_noise=`). The defaults change nothing, bit
// for bit: each override is applied only when it differs from its default.
struct WorldOverrides {
  // [m] added to the posture problem's CoM x target before the IK solve (the hands, feet and nominal
  // posture stay as the scenario poses them; a wall/armrests placed at the hands follow the hands).
  double start_com_dx = 0.0;
  // Every body's mass and rotational inertia multiplied by this, in the SIMULATED robot only (the
  // initial-posture IK and everything outside the plant keep the URDF's values).
  double mass_scale = 1.0;
  // [m] added to every body's CoM, in the body's frame (a body = a URDF link moved by a joint with the
  // links fixed to it merged in: soles, hands, imu), SIMULATED robot only; the rotational inertia about the
  // CoM is kept.
  Eigen::Vector3d com_offset = Eigen::Vector3d::Zero();
  std::optional<double> ground_friction;     // replaces scene.ground.friction (the contact's mu)
  std::optional<double> sensor_noise_scale;  // white-noise std devs = scale x referenceSensorNoise()
                                             // (seed and biases stay the physics config's)

  // Accepted ranges (the plant and sim_bridge's --set parser both check them).
  static constexpr double kStartComDxMax = 0.15;  // |start_com_dx| [m]
  static constexpr double kMassScaleMin = 0.8, kMassScaleMax = 1.2;
  static constexpr double kComOffsetMax = 0.05;  // |each component| [m]
  static constexpr double kFrictionMin = 0.1, kFrictionMax = 2.0;
  static constexpr double kSensorNoiseScaleMax = 10.0;  // [0, max]

  bool isDefault() const {
    return start_com_dx == 0.0 && mass_scale == 1.0 && com_offset == Eigen::Vector3d::Zero() &&
           !ground_friction && !sensor_noise_scale;
  }
};

// Builds the world: loads the URDF, solves the scenario's initial posture (toro_posture IK), places the
// robot and the scene, checks nothing interpenetrates. Throws WorldConfigError (naming the scenario
// file) on any problem: IK not converged, penetration at spawn, bad URDF (the model's message), an
// override out of its range or a friction override without a ground ("overrides.<field>: ...").
// With overrides: the IK solves the nominal robot's posture (with the shifted CoM x target); the mass and
// CoM changes are then applied to the simulated bodies, so model() and the ground truth (CoM) describe
// the simulated robot.
std::unique_ptr<BulletWorldPlant> makeBulletWorldPlant(const ScenarioConfig& scenario,
                                                       const PhysicsConfig& physics,
                                                       const WorldOverrides& overrides = {});

}  // namespace toro::sim
