// toro_model: rigid-body model of a floating-base robot loaded from URDF, and its dynamics
// (Featherstone's algorithms implemented on Eigen; no external dynamics library).
//
// ============================== CONVENTIONS (used by every function) ==============================
// Model/Data split as in Pinocchio: `Model` is immutable after loading; `Data` holds every per-call
// workspace and result, preallocated by `Data(model)`. One Data per thread.
//
// Bodies: body 0 is the root (URDF root link, the free-flyer "base"); body b >= 1 is moved by the
// movable joint j = b - 1 and carries every link attached to it through fixed joints (merged). The
// body frame of body b is the frame of its URDF joint (= the child link frame of that joint).
// Joint order = depth-first from the root, siblings in the order their <joint> elements appear in the
// URDF file. parent[b] < b for every b >= 1.
//
// Configuration q (size nq):
//   floating base: q = [p_base (3, world), quaternion of the base orientation (x, y, z, w) (4),
//                       joint positions (n)]                                   nq = 7 + n
//   fixed base:    q = [joint positions (n)]                                   nq = n
// Velocity v (size nv):
//   floating base: v = [ṗ_base: linear velocity of the base-frame origin, WORLD axes (3),
//                       ω_base: angular velocity of the base, WORLD axes (3),
//                       joint velocities (n)]                                  nv = 6 + n
//   i.e. a world-aligned ("mixed") free-flyer velocity: the base part is d/dt of (p_base, R_base) as
//   (ṗ, ω) with Ṙ = [ω]× R. v̇ is the time derivative of v (so the base part of v̇ is (p̈, ω̇)).
//   fixed base:    v = [joint velocities (n)]                                  nv = n
// Generalized forces τ (size nv) are dual to v: the base part is (force (3), torque about the base
//   origin (3)), both in WORLD axes.
// Every 6-vector is ordered (linear; angular); every wrench (force; torque).
// Frame Jacobians / velocities / accelerations are world-aligned at the frame origin ("LOCAL_WORLD_ALIGNED"):
//   J_f v = (ṗ_f, ω_f), both in world axes, ṗ_f the velocity of the frame origin.
// Gravity: model.gravity (default (0, 0, -9.81) m/s², world).
//
// Typical use, per control tick (no heap allocation after Data construction):
//   forwardKinematics(model, data, q, v);   // REQUIRED first: every other function reads its result
//   crba(model, data);  nonLinearEffects(model, data);  computeCentroidalMap(model, data); ...
//   frameJacobian(model, data, sole, J);  frameClassicalAccelerationBias(model, data, sole);
// Functions marked "needs FK(q)" read the poses of the last forwardKinematics call; "needs FK(q, v)"
// also read the velocities (forwardKinematics with v). Calling them with stale data gives stale results.
//
// Real-time promise (every function below except the loaders, Model/Data construction and
// frameId/jointId lookups by name): no heap allocation, no exception, no blocking, bounded loops
// (O(nbodies) or O(nbodies * depth)). Arguments of wrong size are a programming error (assert).
// ==================================================================================================
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <stdexcept>
#include <string>
#include <vector>

namespace toro::model {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Matrix3Xd = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// Thrown by the loaders. what() names the input (file path or "<string>") and the problem, with the
// URDF line number where the problem is tied to an element.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class BaseType { kFloating, kFixed };
// Continuous URDF joints are kRevolute with infinite position limits.
enum class JointType { kRevolute, kPrismatic };

// A named frame rigidly attached to a body: every URDF link (its link frame), including links merged
// into a parent body through fixed joints.
struct Frame {
  std::string name;
  int body = 0;                                                 // body the frame is attached to
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();  // frame pose in the body frame
};

struct Model {
  std::string name;  // URDF robot name
  BaseType base_type = BaseType::kFloating;
  int nq = 0;       // configuration size
  int nv = 0;       // velocity size
  int njoints = 0;  // n: number of movable (revolute/prismatic) joints
  int nbodies = 0;  // njoints + 1

  // ---- per body b in [0, nbodies) ----
  std::vector<int> parent;                         // parent[0] = -1
  std::vector<std::string> body_names;             // URDF link that defines the body frame
  std::vector<Eigen::Isometry3d> joint_placement;  // body-b frame in the parent body frame at q_j = 0
  std::vector<JointType> joint_type;               // entry 0 unused
  std::vector<Eigen::Vector3d> joint_axis;         // unit axis in the body-b frame; entry 0 unused
  std::vector<double> body_mass;                   // merged mass [kg], > 0
  std::vector<Eigen::Vector3d> body_com;           // merged CoM in the body frame [m]
  std::vector<Eigen::Matrix3d> body_inertia;       // merged rotational inertia about the CoM, body axes

  // ---- per joint j in [0, njoints); joint j moves body j + 1 ----
  std::vector<std::string> joint_names;
  Eigen::VectorXd lower_position_limit;  // [rad or m]; -inf for continuous joints
  Eigen::VectorXd upper_position_limit;  // +inf for continuous joints
  Eigen::VectorXd velocity_limit;        // [rad/s or m/s]
  Eigen::VectorXd effort_limit;          // [Nm or N]

  std::vector<Frame> frames;  // one per URDF link, in URDF file order of the <link> elements

  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  double total_mass = 0.0;

  int baseNq() const { return base_type == BaseType::kFloating ? 7 : 0; }
  int baseNv() const { return base_type == BaseType::kFloating ? 6 : 0; }
  int jointIdxQ(int joint) const { return baseNq() + joint; }  // index of joint j in q
  int jointIdxV(int joint) const { return baseNv() + joint; }  // index of joint j in v

  // Lookups by name (not real-time). The find* variants return -1 when absent; the *Id variants
  // throw ModelError naming the missing name.
  int findFrame(const std::string& frame_name) const;
  int findJoint(const std::string& joint_name) const;
  int frameId(const std::string& frame_name) const;
  int jointId(const std::string& joint_name) const;
};

// Loaders. Accepted joint types: revolute, continuous, prismatic, fixed (fixed joints merge the
// child link into the parent body; the child link stays available as a Frame). Rejected with a
// ModelError: missing/unreadable file, malformed XML (with line), unknown or unsupported joint types
// (floating, planar), zero axis, joints naming missing links, a link with two parents, kinematic
// loops, several root links, negative mass on any link, non-positive-definite or physically
// inconsistent (triangle inequality) inertia on any link with mass > 0, a body (root or moved by a
// joint, after merging) whose total mass is zero, and invalid limits (lower > upper, negative
// velocity/effort). Links without <inertial> are massless; they are fine only if merged into a body
// with mass (e.g. sole or tool frames).
// Loading is not real-time and not safe to run concurrently with other urdfdom users (urdfdom logs
// through console_bridge's process-wide handler, which the loader borrows to report urdfdom's reason).
Model loadModelFromUrdfFile(const std::string& path, BaseType base_type = BaseType::kFloating);
// `source_name` is used in error messages in place of a file path.
Model loadModelFromUrdfString(const std::string& urdf_xml, BaseType base_type = BaseType::kFloating,
                              const std::string& source_name = "<urdf string>");

// Configuration helpers (real-time safe).
// neutral: base at the origin, identity orientation, joints at 0 clamped into their position limits.
Eigen::VectorXd neutral(const Model& model);  // allocates the returned vector (not for the RT loop)
// q_out (nq) = q (nq) ⊕ v (nv) * dt: joints and base position move linearly, the base orientation by
// the exact exponential of the world angular velocity: R' = exp(dt [ω]×) R. q_out may alias q.
void integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& v, double dt, Eigen::Ref<Eigen::VectorXd> q_out);
// v_out (nv) such that integrate(q0, v_out, 1) == q1 (base rotation by the log map, shortest way).
void difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                const Eigen::Ref<const Eigen::VectorXd>& q1, Eigen::Ref<Eigen::VectorXd> v_out);
// Input check for states coming from outside (sensors, files, CLI; not real-time: builds a string).
// Returns "" if q (nq) and v (nv) have the right sizes, are finite and the quaternion has unit norm
// within 1e-6; otherwise a message naming the offending entry (joint name or base component).
// Joint limits are not checked (a simulated or measured state may exceed them slightly).
std::string describeInvalidState(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                                 const Eigen::Ref<const Eigen::VectorXd>& v);
// Normalizes the quaternion part of q (nq) in place (no-op for a fixed base).
void normalizeConfiguration(const Model& model, Eigen::Ref<Eigen::VectorXd> q);

struct Data {
  explicit Data(const Model& model);

  // ---- forwardKinematics ----
  std::vector<Eigen::Isometry3d> body_pose;   // nbodies: body frame in world
  std::vector<Eigen::Isometry3d> frame_pose;  // model.frames.size(): frame in world
  // Spatial quantities in world Plücker coordinates (origin at the world origin, world axes,
  // (linear; angular)): body velocity, and body acceleration for v̇ = 0 without gravity.
  std::vector<Vector6d> body_velocity;            // nbodies (zero if FK was called without v)
  std::vector<Vector6d> body_bias_acceleration;   // nbodies
  std::vector<Eigen::Vector3d> joint_axis_world;  // nbodies: model.joint_axis in world axes
  bool has_velocity = false;                      // true after forwardKinematics(q, v)
  Eigen::VectorXd q;                              // nq: copy of the last forwardKinematics q
  Eigen::VectorXd v;                              // nv: copy of the last forwardKinematics v (0 without v)

  // ---- results ----
  Eigen::MatrixXd M;    // nv x nv  crba: joint-space inertia (upper and lower triangles filled)
  Eigen::MatrixXd C;    // nv x nv  computeCoriolisMatrix
  Eigen::VectorXd h;    // nv       nonLinearEffects: C v + g
  Eigen::VectorXd g;    // nv       computeGeneralizedGravity
  Eigen::VectorXd tau;  // nv       rnea
  Eigen::VectorXd ddq;  // nv       forwardDynamics: v̇
  Eigen::Vector3d com = Eigen::Vector3d::Zero();           // centerOfMass: world CoM position
  Eigen::Vector3d com_velocity = Eigen::Vector3d::Zero();  // centerOfMass (needs FK(q, v))
  Matrix3Xd Jcom;                                          // 3 x nv   centerOfMassJacobian: ċ = Jcom v
  Matrix6Xd Ag;                       // 6 x nv   computeCentroidalMap: h_G = Ag v, (linear; angular) momentum
                                      //          about the CoM in world axes
  Vector6d dAg_v = Vector6d::Zero();  // computeCentroidalMapTimeVariation: Ȧg v (= ḣ_G at v̇ = 0)
  Vector6d hg = Vector6d::Zero();     // computeCentroidalMapTimeVariation: h_G = Ag v

  // ---- paper CoM coordinates (eq. (1)), computeCentroidalCoordinates (floating base only) ----
  // (ν_c, q̇) = T v with ν_c = (ẋ_c, ω_b): CoM velocity (world) and base angular velocity (world).
  Eigen::MatrixXd T;     // nv x nv  = [[I, -[c - p_b]×, Jcom_q], [0, I, 0], [0, 0, I]]
  Eigen::MatrixXd Tinv;  // nv x nv  = [[I,  [c - p_b]×, -Jcom_q], [0, I, 0], [0, 0, I]]
  Eigen::MatrixXd Mc;    // nv x nv  = T^-T M T^-1 (top-left 3x3 block = m I, decoupled)
  Eigen::MatrixXd Cc;    // nv x nv  = T^-T (C - M T^-1 Ṫ) T^-1 (Ṁc - 2 Cc skew-symmetric)
  Eigen::VectorXd gc;    // nv       = T^-T g = (-m g0, 0, 0) (the paper's (-w_g, 0))
  Eigen::VectorXd hc;    // nv       = Cc (T v) + gc

  // ---- workspace (internal; do not rely on contents) ----
  std::vector<Matrix6d> body_inertia_world;       // nbodies: spatial inertia, world Plücker coordinates
  std::vector<Matrix6d> composite_inertia;        // nbodies
  std::vector<Matrix6d> composite_bias;           // nbodies (Coriolis algorithm)
  std::vector<Vector6d> body_acceleration;        // nbodies
  std::vector<Vector6d> body_force;               // nbodies
  Matrix6Xd S;                                    // 6 x nv: motion subspace columns, world Plücker
  Matrix6Xd Sdot;                                 // 6 x nv: their time derivative
  std::vector<double> subtree_mass;               // nbodies
  std::vector<Eigen::Vector3d> subtree_mass_com;  // nbodies: Σ m_i c_i over the subtree (world)
  Eigen::MatrixXd work_nv_nv;                     // nv x nv
  Eigen::VectorXd work_nv;                        // nv
  Eigen::VectorXd work_nv2;                       // nv
  Matrix3Xd dJcom;                                // 3 x nv
  Eigen::LLT<Eigen::MatrixXd> llt;                // nv
};

// ---------------------------------- kinematics ----------------------------------
// q: nq. Body and frame poses (data.body_pose, data.frame_pose); clears velocities.
void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q);
// q: nq, v: nv. Poses, body velocities and velocity-product accelerations (for J̇ v).
void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& v);

// Needs FK(q). Frame pose in world (= data.frame_pose[frame]).
inline const Eigen::Isometry3d& framePose(const Model&, const Data& data, int frame) {
  return data.frame_pose[static_cast<size_t>(frame)];
}
// Needs FK(q, v). (ṗ_f, ω_f): frame origin velocity and angular velocity, world axes (6).
Vector6d frameVelocity(const Model& model, const Data& data, int frame);
// Needs FK(q). J (6 x nv, caller-allocated): world-aligned frame Jacobian, (ṗ_f, ω_f) = J v.
void frameJacobian(const Model& model, const Data& data, int frame, Eigen::Ref<Eigen::MatrixXd> J);
// Needs FK(q, v). J̇ v (6): (p̈_f, ω̇_f) of the frame for v̇ = 0 (classical, not spatial, acceleration),
// so that (p̈_f, ω̇_f) = J v̇ + J̇ v.
Vector6d frameClassicalAccelerationBias(const Model& model, const Data& data, int frame);

// ------------------------------------ CoM ------------------------------------
// Needs FK(q) (and FK(q, v) for data.com_velocity, else it is set to zero). Returns data.com.
const Eigen::Vector3d& centerOfMass(const Model& model, Data& data);
// Needs FK(q). data.Jcom (3 x nv) and data.com. ċ = Jcom v.
void centerOfMassJacobian(const Model& model, Data& data);

// ---------------------------------- dynamics ----------------------------------
// Needs FK(q). data.M (nv x nv): joint-space inertia matrix, Composite Rigid Body Algorithm.
void crba(const Model& model, Data& data);
// Needs FK(q, v). a: nv (v̇). data.tau (nv) = M v̇ + C v + g: Recursive Newton-Euler (with gravity).
// Returns data.tau.
const Eigen::VectorXd& rnea(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& a);
// Needs FK(q, v). data.h (nv) = C(q, v) v + g(q) (RNEA with v̇ = 0).
const Eigen::VectorXd& nonLinearEffects(const Model& model, Data& data);
// Needs FK(q). data.g (nv) = g(q) (RNEA with v = v̇ = 0).
const Eigen::VectorXd& computeGeneralizedGravity(const Model& model, Data& data);
// Needs FK(q, v). data.C (nv x nv): Coriolis matrix with C v = h - g and Ṁ - 2C skew-symmetric.
// Construction: C = Σ_i J_iᵀ (I_i J̇_i + B_i(v_i) J_i) with the body Coriolis factor
// B(v) = ½ (v×* I + (I v)×̄* - I v×) (Niemeyer-Slotine), evaluated by the O(n·depth) recursion of
// Echeandia & Wensing, "Numerical methods to compute the Coriolis matrix and Christoffel symbols for
// rigid-body systems", JCND 2021 (Christoffel-consistent).
void computeCoriolisMatrix(const Model& model, Data& data);
// Needs crba (data.M) and nonLinearEffects (data.h). tau: nv. data.ddq (nv) = M⁻¹ (τ - h).
// Returns data.ddq. (Cholesky into preallocated storage.)
const Eigen::VectorXd& forwardDynamics(const Model& model, Data& data,
                                       const Eigen::Ref<const Eigen::VectorXd>& tau);
// Kinetic energy ½ vᵀ M v from the body velocities (needs FK(q, v)); potential energy -Σ m_i g·c_i
// (needs FK(q)).
double kineticEnergy(const Model& model, const Data& data);
double potentialEnergy(const Model& model, const Data& data);

// --------------------------------- centroidal ---------------------------------
// Needs FK(q). data.Ag (6 x nv): centroidal momentum matrix (Orin et al. 2013), h_G = Ag v =
// (linear momentum; angular momentum about the CoM), world axes. Also sets data.com.
void computeCentroidalMap(const Model& model, Data& data);
// Needs FK(q, v). data.dAg_v (6) = Ȧg v = ḣ_G for v̇ = 0, data.hg (6) = h_G, data.com, data.com_velocity.
void computeCentroidalMapTimeVariation(const Model& model, Data& data);

// --------------------------- paper CoM coordinates eq. (1) ---------------------------
// Floating base only. Needs FK(q, v), crba, computeCoriolisMatrix and nonLinearEffects/g
// (data.M, data.C, data.g) and centerOfMassJacobian (data.Jcom). Fills data.T, data.Tinv, data.Mc,
// data.Cc, data.gc, data.hc of the paper's eq. (1):
//   Mc (ν̇_c, q̈) + Cc (ν_c, q̇) + gc = T^-T τ_gen,   with (ν_c, q̇) = T v,
// where τ_gen (nv) is the generalized force in our coordinates (J^T F maps to T^-T J^T F = (J T^-1)^T F).
void computeCentroidalCoordinates(const Model& model, Data& data);
// J_out (rows x nv) = J (rows x nv) T^-1: a Jacobian w.r.t. v turned into one w.r.t. (ν_c, q̇).
// Needs computeCentroidalCoordinates (or at least centerOfMassJacobian + FK). J_out may alias J.
void rightMultiplyTinv(const Model& model, const Data& data, const Eigen::Ref<const Eigen::MatrixXd>& J,
                       Eigen::Ref<Eigen::MatrixXd> J_out);

}  // namespace toro::model
