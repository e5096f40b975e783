#pragma once
// State estimation of the floating base and the centroidal quantities (Zambella et al., RA-L 2023,
// §II-D, §IV-A eq. (23)-(24)). Knows nothing of DDS: the node converts samples to SensorFrame/TruthFrame and
// EstimateFrame.
//
// Frames and conventions
//   World = the paper's {I}: z up, origin on the ground midway between the sole centres (r_sole/l_sole
//   frame origins) at initialisation. Vectors in world axes unless a field says otherwise.
//   Base = the URDF root (pelvis). The IMU frame `imu` is rigidly attached to the base (toro.urdf: at the
//   pelvis origin, pelvis-aligned); its orientation in the world and its angular velocity give the base's.
//
// What one estimation step computes (StateEstimator::step)
//   1. Contacts: normal force (contact-frame z) with hysteresis (ContactHysteresis).
//   2. Base orientation R_b = R_imu R_bi^T (R_bi: imu placement in the base), ω_b = R_imu ω_imu.
//   3. Forward kinematics with the base at the world origin, orientation R_b, measured q, and velocity
//      (0, ω_b, q̇): for each sole i, d_i = R_b r_i (sole position relative to the base, world axes) and
//      ḋ_i = ω_b × d_i + J_i,q q̇ (its velocity if the base origin stood still).
//   4. Initialisation, at the first tick with both soles in contact: p_b = -(d_r + d_l)/2, so the sole
//      midpoint is the world origin and the soles' mean height is 0; each sole's pose is anchored:
//      a_i = p_b + d_i, A_i = R_i (sole orientation). Before that the estimate is not valid.
//   5. A sole that touches down later is anchored at a_i = p̂_b + d_i with p̂_b after this tick's filter
//      update (step 7), which the soles anchored before carry; it joins the average from the next tick.
//   6. Leg kinematics. The material point of a sole in contact under its centre of pressure
//      c_i = (-τ_y/f_z, τ_x/f_z, 0) (sole frame, clamped to the sole rectangle) is stationary: for a flat
//      sole every point is, and a sole rolling about an edge (heel or toe lift) rolls about the edge the
//      CoP sits on. With R_i, ω_i the sole's orientation and angular velocity from the same kinematics:
//        p_kin,i = a_i + A_i c_i - (d_i + R_i c_i),   v_kin,i = -(ḋ_i + ω_i × R_i c_i)
//      (for a flat sole R_i = A_i and p_kin,i = a_i - d_i), averaged with normal-force weights
//      w_i = max(f_n,i, min_foot_weight): p_kin = Σ w_i p_kin,i / Σ w_i, v_kin = Σ w_i v_kin,i / Σ w_i.
//   7. Complementary filter (no correction while no sole is in contact):
//        a = R_imu f_imu + g                                        (IMU specific force f_imu)
//        v̂⁺ = v̂ + T (a + L_v (v_kin - v̂))
//        p̂⁺ = p̂ + T ((v̂ + v̂⁺)/2 + L_p (p_kin - p̂))
//   8. CoM: x_c = com(q) = p̂_b + c_rel, ẋ_c = J_com v = v̂_b + ċ_rel (translation invariance of the
//      CoM Jacobian: its base-linear block is the identity), CAM = angular part of A_G v (about the CoM,
//      invariant to a uniform translation).
//   9. CoM observer eq. (23)-(24) (CoMObserver) with ẍ_c^est = (f_c + m g)/m, f_c the CoM force achieved by
//      the whole-body controller in the previous tick (the sum of its contact forces, which includes the
//      support against gravity; g = (0, 0, -9.81)); ẍ_c^est = 0 without a controller.
//  10. DCM ξ = x̂_c + b ẋ̂_c, VRP v = x̂_c - b² ẍ_c^est, b = sqrt(Δz/g), Δz from the configuration or the
//      CoM height at initialisation (§II-D).
//
// Truth mode (StateEstimator::stepFromTruth), FOR DIAGNOSIS ONLY: base pose/twist, CoM and CoM velocity
// are the simulator's ground truth; the CoM acceleration is (Σ f_contact + f_ext)/m + g from the true
// contact forces; DCM/VRP/CAM are computed from them. Contacts, validity and b follow the same rules.
#include <array>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "toro/core/robot_layout.hpp"
#include "toro/core/types.hpp"
#include "toro/model/model.hpp"
#include "toro/state_estimator/com_observer.hpp"
#include "toro/state_estimator/config.hpp"

namespace toro::estimation {

using toro::Quat;
using toro::Vec3;

struct SensorFrame {
  double time = 0;                                  // [s] sim/robot time of the tick
  std::size_t num_joints = 0;                       // must equal the model's (kNumJoints)
  std::array<double, kNumJoints> q{}, qd{}, tau{};  // [rad], [rad/s], [N m]
  Quat imu_orientation;                             // IMU frame in world
  Vec3 imu_angular_velocity;                        // [rad/s], IMU frame
  Vec3 imu_linear_acceleration;                     // [m/s^2] specific force (gravity included), IMU frame
  std::array<Vec3, kNumContacts> contact_force{};   // [N], contact frame (z = surface normal)
  std::array<Vec3, kNumContacts> contact_torque{};  // [N m], contact frame, about its origin
};

/// The CoM force the whole-body controller achieved in the previous tick (WbcStatus(k-1)
/// com_wrench_achieved.force: Ad^T w of its QP solution, world). `available` false when the controller
/// is not running or gave no solution.
struct CoMForceFeedback {
  bool available = false;
  Vec3 force;  // [N] world, sum of the contact forces (includes the support against gravity)
};

/// Simulator ground truth of a tick (truth mode and error evaluation only).
struct TruthFrame {
  Vec3 base_position;                                    // [m] world
  Quat base_orientation;                                 // base in world
  Vec3 base_linear_velocity, base_angular_velocity;      // [m/s], [rad/s] world
  Vec3 com, com_velocity;                                // [m], [m/s] world
  std::array<Vec3, kNumContacts> contact_force_world{};  // [N] force of the environment on the robot
  Vec3 external_force;                                   // [N] perturbation applied (world)
};

enum class EstimateSource : std::uint8_t { kEstimated, kTruth };

/// Why a step rejected its input (the estimate then keeps its previous value, see StateEstimator::step).
enum class InputFault : std::uint8_t {
  kNone,
  kJointCount,      // num_joints differs from the model's
  kJointPosition,   // non-finite q (fault_index = joint)
  kJointVelocity,   // non-finite q̇ (fault_index = joint)
  kImuOrientation,  // non-finite or not a unit quaternion (|q| off by more than 1e-3)
  kImuAngularVelocity,
  kImuAcceleration,
  kContactForce,  // non-finite force (fault_index = contact)
  kTruth,         // non-finite ground truth (truth mode)
};
const char* toString(InputFault f) noexcept;

struct EstimateFrame {
  double time = 0;
  EstimateSource source = EstimateSource::kEstimated;
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> q{}, qd{};
  Quat base_orientation;
  Vec3 base_position, base_linear_velocity, base_angular_velocity;  // world [m], [m/s], [rad/s]
  // Observer outputs x̂_c eq. (24), ẋ̂_c eq. (23), ẍ_c^est [m, m/s, m/s^2].
  Vec3 com, com_velocity, com_acceleration;
  Vec3 com_measured, com_velocity_measured;  // x_c^meas, ẋ_c^meas (kinematics + base filter)
  Vec3 dcm, vrp;                             // [m]
  double dcm_time_constant = 0;              // b [s]
  Vec3 cam;                                  // centroidal angular momentum, about the CoM [kg m^2/s]
  Vec3 base_position_kinematic, base_velocity_kinematic;  // p_kin, v_kin (valid while a sole is in contact)
  std::array<bool, kNumContacts> contact{};
  int soles_in_contact = 0;
  bool com_force_used = false;  // ẍ_c^est came from the controller this tick
  bool valid = false;           // initialised (both soles were in contact at least once) and input accepted
  InputFault fault = InputFault::kNone;
  std::size_t fault_index = 0;
};

class StateEstimator {
 public:
  /// Copies the model (floating base, 27 joints in the kJointNames order, frames r_sole, l_sole, imu with
  /// the imu at the base origin). Throws std::invalid_argument naming the problem otherwise. Start-up only.
  StateEstimator(const model::Model& model, const EstimatorConfig& config);

  /// One estimation step (see the file comment). Real-time: no allocation, no exceptions, bounded loops
  /// (O(bodies)). Bad input (InputFault) leaves the internal state untouched and returns the previous
  /// estimate with `fault` set and `valid` false for this tick. `com_force` (the wbc's) feeds eq. (23)
  /// unless the configuration takes the contact sensors' (EstimatorConfig::observer_acceleration).
  void step(const SensorFrame& in, const CoMForceFeedback& com_force, EstimateFrame& out) noexcept;

  /// Truth mode, FOR DIAGNOSIS ONLY: see the file comment. Same real-time promise as step().
  void stepFromTruth(const SensorFrame& in, const TruthFrame& truth, EstimateFrame& out) noexcept;

  bool initialised() const noexcept { return initialised_; }
  /// Anchored world position of sole i (0 = r_sole, 1 = l_sole) [m].
  const Eigen::Vector3d& soleAnchor(int i) const noexcept { return anchor_[static_cast<std::size_t>(i)]; }
  double dcmTimeConstantValue() const noexcept { return b_; }
  const EstimatorConfig& config() const noexcept { return config_; }
  const model::Model& model() const noexcept { return model_; }

 private:
  bool checkInput(const SensorFrame& in, EstimateFrame& out) const noexcept;
  void updateContacts(const SensorFrame& in) noexcept;
  double timeStep(double time) noexcept;
  void copyCommon(const SensorFrame& in, EstimateFrame& out) const noexcept;

  // The pieces of step(), in its order. Each keeps step()'s real-time promise (no allocation, no
  // exception, bounded loops) and its floating-point operations in their order (lockstep runs stay
  // bit-identical).

  /// Step 3 of the file comment: the base orientation and the soles' poses and velocities with the base
  /// origin held at the world origin.
  struct SoleKinematics {
    Eigen::Matrix3d R_world_imu, R_b;
    Eigen::Vector3d omega;
    std::array<Eigen::Vector3d, 2> d, dd, w_sole;
    std::array<Eigen::Matrix3d, 2> R_sole;
  };
  /// Forward kinematics of q_, v_ into `k` (step 3). Real-time safe.
  void soleKinematics(const Eigen::Matrix3d& R_imu, const Eigen::Vector3d& w_imu, SoleKinematics& k) noexcept;
  /// The first tick on both feet: the world yaw (align_yaw_to_feet, `k` recomputed), {I} and the sole
  /// anchors (step 4). Real-time safe.
  void initialiseOnFeet(const Eigen::Matrix3d& R_imu, const Eigen::Vector3d& w_imu,
                        const std::array<double, 2>& weight, SoleKinematics& k) noexcept;
  /// The force-weighted base position and velocity from the anchored soles in contact (step 6), added
  /// to p_kin, v_kin (zero on entry); false when no sole carries the estimate. Real-time safe.
  bool legKinematics(const SensorFrame& in, const std::array<double, 2>& weight, const SoleKinematics& k,
                     const std::array<bool, 2>& touchdown, Eigen::Vector3d& p_kin,
                     Eigen::Vector3d& v_kin) const noexcept;
  /// The complementary filter of p_, v_base_ (step 7). Real-time safe.
  void filterBase(double dt, const SoleKinematics& k, const Eigen::Vector3d& f_imu, bool have_kin,
                  const Eigen::Vector3d& p_kin, const Eigen::Vector3d& v_kin) noexcept;
  /// The CoM observer of eq. (23)-(24) (step 9); returns the CoM acceleration it used. Real-time safe.
  Eigen::Vector3d observeCom(double dt, const CoMForceFeedback& com_force, bool initialised_now,
                             const Eigen::Vector3d& x_meas, const Eigen::Vector3d& xd_meas,
                             EstimateFrame& out) noexcept;

  model::Model model_;
  model::Data data_;
  EstimatorConfig config_;
  CoMObserver observer_;
  int frame_sole_[2] = {0, 0};
  std::array<int, kNumContacts> frame_contact_{};  // the contact sensors' frames (kContactFrameNames)
  Eigen::Matrix3d R_base_imu_ = Eigen::Matrix3d::Identity();  // imu orientation in the base frame
  Eigen::VectorXd q_, v_;                                     // nq, nv workspaces
  std::array<bool, kNumContacts> contact_{};
  std::array<bool, 2> sole_was_in_contact_{};
  std::array<Eigen::Vector3d, 2> anchor_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<Eigen::Matrix3d, 2> anchor_R_{Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()};
  bool initialised_ = false;
  bool have_time_ = false;
  double last_time_ = 0;
  double b_ = 0;
  Eigen::Matrix3d R_yaw_ = Eigen::Matrix3d::Identity();  // align_yaw_to_feet: world <- IMU-reference yaw
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero(), v_base_ = Eigen::Vector3d::Zero();  // p̂_b, v̂_b
  EstimateFrame last_{};
};

/// TRUTH MODE (diagnosis only): the estimate of a tick from the simulator's truth. `truth` nullptr (none
/// arrived yet): an invalid, empty estimate; a truth that is not of this tick (`truth_of_tick` false): the
/// estimate is computed but marked invalid (a stale truth is no estimate). Real-time safe.
void estimateFromTruth(StateEstimator& estimator, const SensorFrame& frame, const TruthFrame* truth,
                       bool truth_of_tick, EstimateFrame& out) noexcept;

}  // namespace toro::estimation
