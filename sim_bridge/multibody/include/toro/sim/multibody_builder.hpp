// btMultiBody from a toro::model::Model, and state conversion between our convention and Bullet's.
//
// Our convention (toro/model/model.hpp): q = [p_base, quat (x,y,z,w), joints], v = [ṗ_base (world),
// ω_base (world), q̇], the base origin being the URDF root link frame, generalized forces dual to v.
// Bullet's: every link frame (base included) sits at the link CoM with principal axes; the base
// velocity is (ω world, CoM velocity world); setupRevolute takes parent-CoM-to-pivot and
// pivot-to-child-CoM offsets. The builder diagonalises each merged body inertia and folds the
// principal rotation into those offsets; MultiBodyMapping keeps the frames to convert back.
//
// Extension point for the simulator: collision shapes are not built here. Attach colliders to the
// Bullet links with `mapping.link_of_body[b]` (-1 = base) and place shapes given in the model body
// frame with `mapping.com_frame_in_body[b].inverse()` (body frame -> Bullet link frame). Links merged
// by fixed joints (feet soles, hands, IMU) have no Bullet link of their own: a shape given in URDF
// link frame f goes on body model.frames[f].body at pose
// com_frame_in_body[body].inverse() * model.frames[f].placement * shape_origin.
// Joint limits are not added here (btMultiBodyJointLimitConstraint needs the world); Bullet joint j
// = model joint j, limits in model.lower/upper_position_limit.
#pragma once

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "toro/model/model.hpp"

namespace toro::sim {

struct MultiBodyMapping {
  std::vector<int> link_of_body;                     // nbodies: Bullet link index, -1 for the base
  std::vector<Eigen::Isometry3d> com_frame_in_body;  // nbodies: Bullet link frame in the body frame
  std::vector<Eigen::Vector3d> principal_inertia;    // nbodies: diagonal inertia given to Bullet
};

struct MultiBodyOptions {
  bool use_gyro_term = true;              // part of the true dynamics: keep on
  double max_coordinate_velocity = 1e30;  // Bullet clamps every coordinate velocity to this
};

struct MultiBodyRobot {
  std::unique_ptr<btMultiBody> body;
  MultiBodyMapping mapping;
};

// Builds and finalizes the btMultiBody: floating base unless model.base_type is kFixed, link
// damping 0, no sleeping, gyroscopic terms on, revolute/prismatic joints in model order (Bullet link
// b - 1 = model body b, joint j = Bullet link j). Not real-time.
MultiBodyRobot buildMultiBody(const toro::model::Model& model, const MultiBodyOptions& options = {});

// Sets Bullet's base pose/velocity and joint positions/velocities from q (nq), v (nv).
void setMultiBodyState(const toro::model::Model& model, const MultiBodyRobot& robot,
                       const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& v);
// Reads Bullet's state back into q (nq), v (nv).
void getMultiBodyState(const toro::model::Model& model, const MultiBodyRobot& robot,
                       Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v);

// Clears Bullet's applied forces, then applies generalized forces tau (nv, our convention: base part
// = (force, torque about the base origin) in world axes, ignored for a fixed base) and, when
// `with_gravity`, model.gravity as a force m_i g at every link CoM (what btMultiBodyDynamicsWorld
// does itself: pass false when stepping a world whose gravity is set). Bullet clears applied forces
// after every world step, so re-apply them before each step.
void applyGeneralizedForces(const toro::model::Model& model, const MultiBodyRobot& robot,
                            const Eigen::Ref<const Eigen::VectorXd>& tau, bool with_gravity);

// Scratch buffers for Bullet's articulated-body algorithm (reuse across calls).
struct AbaScratch {
  btAlignedObjectArray<btScalar> r;
  btAlignedObjectArray<btVector3> v;
  btAlignedObjectArray<btMatrix3x3> m;
};

// Forward dynamics by btMultiBody::computeAccelerationsArticulatedBodyAlgorithmMultiDof with the
// current Bullet state and applied forces; writes v̇ (nv) in our convention. Bullet's velocities are
// left as they were on entry.
void computeBulletAccelerations(const toro::model::Model& model, const MultiBodyRobot& robot,
                                AbaScratch& scratch, Eigen::Ref<Eigen::VectorXd> vdot);

}  // namespace toro::sim
