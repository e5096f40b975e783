#include "toro/sim/bullet_world_plant.hpp"

#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>

#include "collision_geometry.hpp"
#include "toro/posture/scenario.hpp"
#include "toro/posture/solver.hpp"
#include "toro/sim/multibody_builder.hpp"

namespace toro::sim {
namespace {

using detail::Primitive;
using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
namespace tm = toro::model;

btVector3 bt(const Vector3d& v) {
  return btVector3(v.x(), v.y(), v.z());
}
Vector3d eig(const btVector3& v) {
  return Vector3d(v.x(), v.y(), v.z());
}
toro::Vec3 vec(const Vector3d& v) {
  return toro::Vec3{v.x(), v.y(), v.z()};
}
toro::Quat quat(const Eigen::Quaterniond& q) {
  return toro::Quat{q.x(), q.y(), q.z(), q.w()};
}

// Contact frame names in kContactNames order.
/// [rad] The largest mirror asymmetry (posture::MirrorAsymmetry) of a start posture solved for a mirror-
/// symmetric problem. The shipped ones are within 1.6 deg (the wall's shoulder yaw twins: toro.urdf's
/// arms differ by 0.2 mm and the arm's redundancy takes it up), the wall's start_com_dx -0.05..0.06 m
/// within 2.1 deg; at -0.06 m the solution is 28 deg off (shoulder roll 82 / 110 deg).
constexpr double kMaxStartAsymmetry = 5.0 * M_PI / 180.0;
constexpr std::array<const char*, kNumContacts> kContactFrames = {"r_sole", "l_sole", "r_hand_contact",
                                                                  "l_hand_contact"};

// Standard normal deviates from std::mt19937_64 (whose sequence the C++ standard fixes) by the Box-Muller
// transform written here, so the noise is identical across standard-library versions.
class GaussianNoise {
 public:
  explicit GaussianNoise(std::uint64_t seed) : rng_(seed) {}
  double operator()(double sigma) noexcept {
    if (sigma == 0.0) return 0.0;
    if (has_spare_) {
      has_spare_ = false;
      return sigma * spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * M_PI * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return sigma * r * std::cos(a);
  }

 private:
  double uniform() noexcept { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }  // [0, 1)
  std::mt19937_64 rng_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// Broadphase filter: the usual group/mask test plus a table of robot collider pairs that never collide.
struct SelfCollisionFilter : public btOverlapFilterCallback {
  const btMultiBody* body = nullptr;
  int nlinks = 0;              // Bullet links; table index = link + 1 (base = 0)
  std::vector<char> excluded;  // (nlinks + 1)^2

  bool needBroadphaseCollision(btBroadphaseProxy* p0, btBroadphaseProxy* p1) const override {
    if (!((p0->m_collisionFilterGroup & p1->m_collisionFilterMask) &&
          (p1->m_collisionFilterGroup & p0->m_collisionFilterMask)))
      return false;
    const auto* c0 =
        btMultiBodyLinkCollider::upcast(static_cast<const btCollisionObject*>(p0->m_clientObject));
    const auto* c1 =
        btMultiBodyLinkCollider::upcast(static_cast<const btCollisionObject*>(p1->m_clientObject));
    if (c0 && c1 && c0->m_multiBody == body && c1->m_multiBody == body) {
      const auto n = static_cast<std::size_t>(nlinks + 1);
      return !excluded[static_cast<std::size_t>(c0->m_link + 1) * n +
                       static_cast<std::size_t>(c1->m_link + 1)];
    }
    return true;
  }
};

struct SceneObject {
  std::string name;
  std::unique_ptr<btBoxShape> shape;
  std::unique_ptr<btCollisionObject> object;
  Isometry3d pose = Isometry3d::Identity();
};

class BulletWorldPlantImpl final : public BulletWorldPlant {
 public:
  BulletWorldPlantImpl(const ScenarioConfig& scenario, const PhysicsConfig& physics,
                       const WorldOverrides& overrides);
  ~BulletWorldPlantImpl() override;

  std::size_t numJoints() const noexcept override { return static_cast<std::size_t>(model_.njoints); }
  std::span<const double> effortLimits() const noexcept override { return effort_limits_; }
  double time() const noexcept override { return static_cast<double>(ticks_) * physics_.control_period; }
  double period() const noexcept override { return physics_.control_period; }
  void step(std::span<const double> torque) noexcept override;
  void read(SensorReadout& out) const noexcept override;
  std::string describe() const override;
  bool hasGroundTruth() const noexcept override { return true; }
  void readGroundTruth(GroundTruthReadout& out) const noexcept override { out = truth_; }
  bool startPush(const std::string& body, const Vec3& force, double duration) override;

  const tm::Model& model() const noexcept override { return model_; }
  void state(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const noexcept override {
    q = q_;
    v = v_;
  }
  const Eigen::VectorXd& initialConfiguration() const noexcept override { return q_init_; }
  const ScenePlacement& placement() const noexcept override { return placement_; }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw WorldConfigError(
        scenario_.source + ": " + what +
        (overrides_.isDefault() ? std::string() : " (world overrides:" + overridesText() + ")"));
  }
  std::string overridesText() const;
  void checkAndApplyConfigOverrides();
  Eigen::VectorXd solveInitialPosture();
  void applyInertialOverrides();
  void placeScene(tm::Data& data);
  void buildWorld();
  // The pieces of buildWorld (start-up only), in its order.
  std::vector<btMultiBodyLinkCollider*> addColliders(btMultiBody* mb);  // per body; nullptr: none
  void excludeSelfCollisionPairs(const btMultiBody* mb,
                                 const std::vector<btMultiBodyLinkCollider*>& collider_of_body);
  void checkInitialSelfCollision(const std::vector<btMultiBodyLinkCollider*>& collider_of_body);
  void addJointLimits(btMultiBody* mb);
  void addSceneBox(const std::string& name, const Vector3d& size, const Vector3d& center, double friction);
  void applySubstepForces() noexcept;
  void accumulateContacts() noexcept;
  void updateSensors() noexcept;
  Isometry3d primitiveWorldPose(const tm::Data& data, int body, const Primitive& p) const {
    return data.body_pose[static_cast<std::size_t>(body)] * p.in_body;
  }

  ScenarioConfig scenario_;
  PhysicsConfig physics_;
  WorldOverrides overrides_;
  tm::Model model_;
  tm::Data data_;
  std::vector<std::vector<Primitive>> primitives_;
  std::vector<double> effort_limits_;
  std::vector<JointFriction> friction_;
  Eigen::VectorXd q_init_, q_, v_;
  ScenePlacement placement_;

  // Bullet (declaration order = reverse destruction order: the world goes first).
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btMultiBodyConstraintSolver> solver_;
  SelfCollisionFilter filter_;
  MultiBodyRobot robot_;
  std::vector<std::unique_ptr<btCompoundShape>> compound_shapes_;
  std::vector<std::unique_ptr<btConvexShape>> child_shapes_;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders_;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits_;
  std::vector<SceneObject> scene_;
  std::unique_ptr<btMultiBodyDynamicsWorld> world_;

  // Per tick.
  std::vector<double> motor_torque_;
  std::int64_t ticks_ = 0;
  std::array<const btCollisionObject*, kNumContacts> contact_collider_{};
  std::array<int, kNumContacts> contact_frame_{};
  std::array<Vector3d, kNumContacts> impulse_force_{}, impulse_moment_{};  // world, moment about the origin
  std::array<double, kNumContacts> impulse_normal_{};
  int imu_frame_ = -1;
  Vector3d imu_velocity_prev_ = Vector3d::Zero();
  GaussianNoise noise_;
  SensorReadout readout_;
  GroundTruthReadout truth_;

  // Push.
  int push_link_ = -2;                            // Bullet link (-1 base), -2 none
  Vector3d push_point_local_ = Vector3d::Zero();  // in the Bullet link frame
  Vector3d push_force_ = Vector3d::Zero();
  std::int64_t push_substeps_left_ = 0;
  Vector3d last_push_force_ = Vector3d::Zero();
};

BulletWorldPlantImpl::BulletWorldPlantImpl(const ScenarioConfig& scenario, const PhysicsConfig& physics,
                                           const WorldOverrides& overrides)
    : scenario_(scenario),
      physics_(physics),
      overrides_(overrides),
      model_([&] {
        try {
          return tm::loadModelFromUrdfFile(scenario.urdf_path);
        } catch (const tm::ModelError& e) {
          throw WorldConfigError(scenario.source + ": urdf: " + e.what());
        }
      }()),
      data_(model_),
      noise_(physics.noise.seed) {
  checkAndApplyConfigOverrides();
  try {
    primitives_ = detail::loadCollisionPrimitives(scenario_.urdf_path, model_);
  } catch (const std::runtime_error& e) {
    fail(std::string("urdf: ") + e.what());
  }
  const auto nj = static_cast<std::size_t>(model_.njoints);
  effort_limits_.assign(model_.effort_limit.data(), model_.effort_limit.data() + nj);
  friction_.assign(nj, physics_.default_joint_friction);
  for (const auto& [name, f] : physics_.joint_friction) {
    const int j = model_.findJoint(name);
    if (j < 0)
      throw WorldConfigError(physics_.source + ": joint_friction.joints." + name + ": no such joint in " +
                             scenario_.urdf_path);
    friction_[static_cast<std::size_t>(j)] = f;
  }
  motor_torque_.assign(nj, 0.0);
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    contact_frame_[c] = model_.findFrame(kContactFrames[c]);
    if (contact_frame_[c] < 0)
      fail(std::string("urdf: the robot has no contact frame '") + kContactFrames[c] + "'");
  }
  imu_frame_ = model_.findFrame("imu");
  if (imu_frame_ < 0) fail("urdf: the robot has no 'imu' frame");
  model_.gravity = physics_.gravity;  // potential energy, gravity terms and the specific force use it

  q_init_ = solveInitialPosture();  // on the nominal (URDF) model
  applyInertialOverrides();         // from here on model_ is the simulated robot
  q_ = q_init_;
  v_ = Eigen::VectorXd::Zero(model_.nv);
  tm::forwardKinematics(model_, data_, q_, v_);
  placeScene(data_);
  buildWorld();
  sizeReadout(readout_);
  tm::forwardKinematics(model_, data_, q_, v_);
  imu_velocity_prev_.setZero();
  // Eigen vectors are not zeroed by value-initialisation: clear the impulse sums before the first
  // readout, or tick 0 reports whatever the heap held (and runs stop being reproducible).
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    impulse_force_[c].setZero();
    impulse_moment_[c].setZero();
    impulse_normal_[c] = 0.0;
  }
  updateSensors();
}

BulletWorldPlantImpl::~BulletWorldPlantImpl() {
  if (world_) {
    for (auto& l : limits_) world_->removeMultiBodyConstraint(l.get());
    for (auto& c : colliders_) world_->removeCollisionObject(c.get());
    for (auto& s : scene_) world_->removeCollisionObject(s.object.get());
    world_->removeMultiBody(robot_.body.get());
  }
  world_.reset();
}

void BulletWorldPlantImpl::checkAndApplyConfigOverrides() {
  const WorldOverrides& o = overrides_;
  auto bad = [&](const std::string& field, const std::string& range, double value) {
    std::ostringstream os;
    os << "overrides." << field << ": must be " << range << " (got " << value << ")";
    fail(os.str());
  };
  if (!(std::abs(o.start_com_dx) <= WorldOverrides::kStartComDxMax))
    bad("start_com_dx", "in [-0.15, 0.15] m", o.start_com_dx);
  if (!(o.mass_scale >= WorldOverrides::kMassScaleMin && o.mass_scale <= WorldOverrides::kMassScaleMax))
    bad("mass_scale", "in [0.8, 1.2]", o.mass_scale);
  for (int k = 0; k < 3; ++k)
    if (!(std::abs(o.com_offset(k)) <= WorldOverrides::kComOffsetMax))
      bad("com_offset", "in [-0.05, 0.05] m per component", o.com_offset(k));
  if (o.ground_friction) {
    const double mu = *o.ground_friction;
    if (!(mu >= WorldOverrides::kFrictionMin && mu <= WorldOverrides::kFrictionMax))
      bad("ground_friction", "in [0.1, 2]", mu);
    if (!scenario_.scene.ground.enabled) fail("overrides.ground_friction: the scenario has no ground");
    scenario_.scene.ground.friction = mu;
  }
  if (o.sensor_noise_scale) {
    const double k = *o.sensor_noise_scale;
    if (!(k >= 0.0 && k <= WorldOverrides::kSensorNoiseScaleMax)) bad("sensor_noise_scale", "in [0, 10]", k);
    const SensorNoise ref = referenceSensorNoise();
    SensorNoise& n = physics_.noise;  // seed and biases stay
    n.joint_position_noise = k * ref.joint_position_noise;
    n.joint_velocity_noise = k * ref.joint_velocity_noise;
    n.joint_torque_noise = k * ref.joint_torque_noise;
    n.wrench_force_noise = k * ref.wrench_force_noise;
    n.wrench_torque_noise = k * ref.wrench_torque_noise;
    n.imu.gyro_noise = k * ref.imu.gyro_noise;
    n.imu.accel_noise = k * ref.imu.accel_noise;
    n.imu.orientation_noise = k * ref.imu.orientation_noise;
  }
}

void BulletWorldPlantImpl::applyInertialOverrides() {
  // Only when set: the defaults leave the URDF's numbers untouched, bit for bit.
  if (overrides_.mass_scale != 1.0) {
    for (auto& m : model_.body_mass) m *= overrides_.mass_scale;
    for (auto& I : model_.body_inertia) I *= overrides_.mass_scale;
    model_.total_mass = 0.0;
    for (double m : model_.body_mass) model_.total_mass += m;
  }
  if (overrides_.com_offset != Vector3d::Zero()) {
    for (auto& c : model_.body_com) c += overrides_.com_offset;
  }
}

Eigen::VectorXd BulletWorldPlantImpl::solveInitialPosture() {
  posture::Scenario posture;
  try {
    posture = scenario_.posture_path.empty() ? posture::standingScenario()
                                             : core::loadConfig<posture::Scenario>(scenario_.posture_path);
  } catch (const posture::ScenarioError& e) {
    fail(std::string("posture: ") + e.what());
  }
  if (overrides_.start_com_dx != 0.0) {
    if (!posture.com_axes[0])
      fail("overrides.start_com_dx: the posture problem " + posture.source + " has no CoM x target");
    posture.com.x() += overrides_.start_com_dx;
  }
  posture::PostureSolution sol;
  try {
    // The IK works with gravity only for nothing; use the loaded model.
    sol = posture::PostureSolver(model_).solve(posture);
  } catch (const posture::ScenarioError& e) {
    fail(std::string("posture: ") + e.what());
  }
  if (!sol.converged) {
    std::ostringstream os;
    os << "posture: the initial-posture IK of " << posture.source
       << " did not converge (max position residual " << sol.max_position_residual << " m)";
    fail(os.str());
  }
  // A problem that is its own mirror image with a lopsided solution: the IK kept the targets by breaking
  // the symmetry on a joint limit (the wall's start 6 cm back: the right knee on its limit margin, the
  // pelvis rolled 9 deg, the arms splayed). That is not the posture asked for; starting from it tests
  // something else.
  if (posture::mirrorSymmetric(posture) && sol.asymmetry.value > kMaxStartAsymmetry) {
    std::ostringstream os;
    os << "posture: the initial-posture IK of " << posture.source;
    if (overrides_.start_com_dx != 0.0) os << " (start_com_dx " << overrides_.start_com_dx << " m)";
    os << " is a mirror-symmetric problem, but its solution is not: " << sol.asymmetry.where << " "
       << sol.asymmetry.value * 180.0 / M_PI << " deg (at most " << kMaxStartAsymmetry * 180.0 / M_PI
       << "); the symmetric posture is not reachable within the joint limits (closest joint "
       << sol.min_limit_distance * 180.0 / M_PI << " deg from its limit)";
    fail(os.str());
  }
  Eigen::VectorXd q = sol.q;
  // Move the robot vertically so its lowest collision point is spawn_gap above the floor: the soles touch
  // z = 0 up to that gap, without interpenetration.
  tm::forwardKinematics(model_, data_, q);
  double lowest = std::numeric_limits<double>::infinity();
  for (int b = 0; b < model_.nbodies; ++b)
    for (const auto& p : primitives_[static_cast<std::size_t>(b)])
      lowest = std::min(lowest, detail::lowestPoint(p, primitiveWorldPose(data_, b, p)));
  if (std::isfinite(lowest)) q(2) += scenario_.scene.spawn_gap - lowest;
  return q;
}

void BulletWorldPlantImpl::placeScene(tm::Data& data) {
  const SceneConfig& sc = scenario_.scene;
  // Hand contact spheres: the sphere primitive of the hand body nearest the contact frame.
  std::array<Vector3d, 2> hand_center{};
  std::array<double, 2> hand_radius{};
  for (int h = 0; h < 2; ++h) {
    const int f = contact_frame_[static_cast<std::size_t>(2 + h)];
    const auto& frame = model_.frames[static_cast<std::size_t>(f)];
    hand_center[static_cast<std::size_t>(h)] = data.frame_pose[static_cast<std::size_t>(f)].translation();
    double best = std::numeric_limits<double>::infinity();
    for (const auto& p : primitives_[static_cast<std::size_t>(frame.body)]) {
      if (p.kind != Primitive::Kind::kSphere) continue;
      const double d = (p.in_body.translation() - frame.placement.translation()).norm();
      if (d < best) {
        best = d;
        hand_radius[static_cast<std::size_t>(h)] = p.dims.x();
      }
    }
    if (!std::isfinite(best))
      fail(std::string("urdf: no contact sphere on the body of ") + kContactFrames[2 + h]);
  }

  if (sc.ground.enabled)
    addSceneBox("ground", Vector3d(20.0, 20.0, 1.0), Vector3d(0, 0, -0.5), sc.ground.friction);
  if (sc.wall.enabled) {
    double x = sc.wall.distance;
    if (sc.wall.at_hands) {
      x = -std::numeric_limits<double>::infinity();
      for (int h = 0; h < 2; ++h) x = std::max(x, hand_center[h].x() + hand_radius[h]);
      if (x <= 0.0) fail("scene.wall.distance: 'hands' but the solved hands are not in front of the feet");
    }
    placement_.has_wall = true;
    placement_.wall_x = x;
    addSceneBox("wall", sc.wall.size, Vector3d(x + sc.wall.size.x() / 2, 0.0, sc.wall.size.z() / 2),
                sc.wall.friction);
  }
  if (sc.chair.enabled) {
    const ChairConfig& ch = sc.chair;
    placement_.has_chair = true;
    for (int h = 0; h < 2; ++h) {
      placement_.armrest_xy[h] = hand_center[h].head<2>();
      placement_.armrest_top[h] =
          ch.armrests_at_hands ? hand_center[h].z() - hand_radius[h] : ch.armrest_height;
      addSceneBox(h == 0 ? "right armrest" : "left armrest", ch.armrest_size,
                  Vector3d(hand_center[h].x(), hand_center[h].y(),
                           placement_.armrest_top[h] - ch.armrest_size.z() / 2),
                  ch.friction);
    }
    double top = ch.seat_height;
    if (ch.seat_at_contact) {
      // Raise the seat from the floor until it touches the robot: moving a shape by its distance to the
      // nearest robot shape can never make them interpenetrate, and converges when the gap is vertical.
      btBoxShape seat(bt(ch.seat_size / 2));
      seat.setMargin(physics_.collision_margin);
      std::vector<std::unique_ptr<btConvexShape>> shapes;
      std::vector<btTransform> poses;
      for (int b = 0; b < model_.nbodies; ++b)
        for (const auto& p : primitives_[static_cast<std::size_t>(b)]) {
          shapes.push_back(detail::makeShape(p, physics_.collision_margin));
          poses.push_back(detail::toBt(primitiveWorldPose(data, b, p)));
        }
      top = 0.0;
      double gap = 1.0;
      for (int it = 0; it < 500 && gap > 1e-7; ++it) {
        const btTransform ts(
            btQuaternion::getIdentity(),
            btVector3(ch.seat_center_xy.x(), ch.seat_center_xy.y(), top - ch.seat_size.z() / 2));
        gap = std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < shapes.size(); ++i)
          gap = std::min(gap, detail::signedDistance(seat, ts, *shapes[i], poses[i]));
        if (gap < 0) fail("scene.chair.seat: the seat footprint starts inside the robot");
        top += gap;
        if (top > 3.0)
          fail("scene.chair.seat.height: 'contact' but no robot part is above the seat footprint");
      }
      if (gap > 1e-6) fail("scene.chair.seat.height: could not bring the seat into contact with the robot");
    }
    placement_.seat_top = top;
    addSceneBox("seat", ch.seat_size,
                Vector3d(ch.seat_center_xy.x(), ch.seat_center_xy.y(), top - ch.seat_size.z() / 2),
                ch.friction);
  }

  // Nothing may start interpenetrating (a contact may touch: distance >= -0.1 mm).
  placement_.min_clearance = std::numeric_limits<double>::infinity();
  for (const auto& obj : scene_) {
    for (int b = 0; b < model_.nbodies; ++b) {
      for (const auto& p : primitives_[static_cast<std::size_t>(b)]) {
        const auto s = detail::makeShape(p, physics_.collision_margin);
        const double d = detail::signedDistance(*obj.shape, detail::toBt(obj.pose), *s,
                                                detail::toBt(primitiveWorldPose(data, b, p)));
        placement_.min_clearance = std::min(placement_.min_clearance, d);
        if (d < -1e-4) {
          std::ostringstream os;
          os << "scene: the " << obj.name << " interpenetrates link '" << p.link << "' by " << -d
             << " m in the initial posture";
          fail(os.str());
        }
      }
    }
  }
}

void BulletWorldPlantImpl::addSceneBox(const std::string& name, const Vector3d& size, const Vector3d& center,
                                       double friction) {
  SceneObject o;
  o.name = name;
  o.shape = std::make_unique<btBoxShape>(bt(size / 2));
  o.shape->setMargin(physics_.collision_margin);
  o.pose.translation() = center;
  o.object = std::make_unique<btCollisionObject>();
  o.object->setCollisionShape(o.shape.get());
  o.object->setWorldTransform(detail::toBt(o.pose));
  o.object->setFriction(friction);
  o.object->setRestitution(physics_.restitution);
  scene_.push_back(std::move(o));
}

void BulletWorldPlantImpl::buildWorld() {
  collision_config_ = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher_ = std::make_unique<btCollisionDispatcher>(collision_config_.get());
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  solver_ = std::make_unique<btMultiBodyConstraintSolver>();
  world_ = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher_.get(), broadphase_.get(), solver_.get(),
                                                      collision_config_.get());
  world_->setGravity(bt(physics_.gravity));
  // Overlapping pairs are otherwise processed in an order that depends on heap addresses, which differ
  // between processes: contact sums then differ in the last bits and lockstep runs stop being
  // bit-reproducible across processes.
  world_->getDispatchInfo().m_deterministicOverlappingPairs = true;
  btContactSolverInfo& info = world_->getSolverInfo();
  info.m_numIterations = physics_.solver_iterations;
  info.m_leastSquaresResidualThreshold = physics_.solver_residual_threshold;
  info.m_erp = physics_.joint_limit_erp;
  info.m_erp2 = physics_.contact_erp;
  info.m_globalCfm = physics_.contact_cfm;
  info.m_frictionERP = physics_.friction_erp;
  info.m_linearSlop = physics_.linear_slop;
  info.m_splitImpulse = false;  // btMultiBodyConstraintSolver does not split multibody contacts anyway
  info.m_restitutionVelocityThreshold = 0.0;
  int mode = SOLVER_USE_2_FRICTION_DIRECTIONS | SOLVER_USE_WARMSTARTING | SOLVER_SIMD;
  if (!physics_.cone_friction) mode |= SOLVER_DISABLE_IMPLICIT_CONE_FRICTION;
  if (physics_.articulated_warmstart) mode |= SOLVER_USE_ARTICULATED_WARMSTARTING;
  info.m_solverMode = mode;

  MultiBodyOptions opt;
  opt.max_coordinate_velocity = 1e30;  // Bullet's default (100) would clamp fast motions
  robot_ = buildMultiBody(model_, opt);
  btMultiBody* mb = robot_.body.get();
  mb->setHasSelfCollision(physics_.self_collision);
  setMultiBodyState(model_, robot_, q_, v_);
  world_->addMultiBody(mb);

  // Colliders: one compound per body holding its URDF primitives, placed in the Bullet link frame.
  btAlignedObjectArray<btQuaternion> w2l;
  btAlignedObjectArray<btVector3> lo;
  w2l.resize(mb->getNumLinks() + 1);
  lo.resize(mb->getNumLinks() + 1);
  mb->forwardKinematics(w2l, lo);
  const std::vector<btMultiBodyLinkCollider*> collider_of_body = addColliders(mb);
  excludeSelfCollisionPairs(mb, collider_of_body);
  world_->getPairCache()->setOverlapFilterCallback(&filter_);
  if (physics_.self_collision) checkInitialSelfCollision(collider_of_body);
  mb->updateCollisionObjectWorldTransforms(w2l, lo);
  for (auto& c : colliders_)
    world_->addCollisionObject(c.get(), btBroadphaseProxy::DefaultFilter, btBroadphaseProxy::AllFilter);
  for (auto& s : scene_)
    world_->addCollisionObject(s.object.get(), btBroadphaseProxy::StaticFilter,
                               btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
  addJointLimits(mb);

  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const int body = model_.frames[static_cast<std::size_t>(contact_frame_[c])].body;
    contact_collider_[c] = collider_of_body[static_cast<std::size_t>(body)];
    if (!contact_collider_[c])
      fail(std::string("urdf: the body of ") + kContactFrames[c] + " has no collision shape");
  }
  world_->updateAabbs();
}

std::vector<btMultiBodyLinkCollider*> BulletWorldPlantImpl::addColliders(btMultiBody* mb) {
  const auto nb = static_cast<std::size_t>(model_.nbodies);
  std::vector<btMultiBodyLinkCollider*> collider_of_body(nb, nullptr);
  for (std::size_t b = 0; b < nb; ++b) {
    if (primitives_[b].empty()) continue;
    auto compound = std::make_unique<btCompoundShape>(false, static_cast<int>(primitives_[b].size()));
    const Isometry3d link_from_body = robot_.mapping.com_frame_in_body[b].inverse();
    for (const auto& p : primitives_[b]) {
      child_shapes_.push_back(detail::makeShape(p, physics_.collision_margin));
      compound->addChildShape(detail::toBt(link_from_body * p.in_body), child_shapes_.back().get());
    }
    const int link = robot_.mapping.link_of_body[b];
    auto col = std::make_unique<btMultiBodyLinkCollider>(mb, link);
    col->setCollisionShape(compound.get());
    col->setFriction(1.0);  // combined friction = product: the scene object's value is the contact's mu
    col->setRestitution(physics_.restitution);
    if (link < 0) {
      mb->setBaseCollider(col.get());
    } else {
      mb->getLink(link).m_collider = col.get();
    }
    collider_of_body[b] = col.get();
    compound_shapes_.push_back(std::move(compound));
    colliders_.push_back(std::move(col));
  }
  return collider_of_body;
}

void BulletWorldPlantImpl::excludeSelfCollisionPairs(
    const btMultiBody* mb, const std::vector<btMultiBodyLinkCollider*>& collider_of_body) {
  // Self-collision exclusions: each collider with its nearest collider-carrying ancestor, plus the
  // configured pairs.
  filter_.body = mb;
  filter_.nlinks = mb->getNumLinks();
  const auto n = static_cast<std::size_t>(filter_.nlinks + 1);
  filter_.excluded.assign(n * n, 0);
  auto exclude = [&](std::size_t b0, std::size_t b1) {
    const auto i = static_cast<std::size_t>(robot_.mapping.link_of_body[b0] + 1);
    const auto k = static_cast<std::size_t>(robot_.mapping.link_of_body[b1] + 1);
    filter_.excluded[i * n + k] = filter_.excluded[k * n + i] = 1;
  };
  for (std::size_t b = 1; b < collider_of_body.size(); ++b) {
    if (!collider_of_body[b]) continue;
    int a = model_.parent[b];
    while (a >= 0 && !collider_of_body[static_cast<std::size_t>(a)])
      a = model_.parent[static_cast<std::size_t>(a)];
    if (a >= 0) exclude(b, static_cast<std::size_t>(a));
  }
  for (const auto& [l0, l1] : physics_.self_collision_exclude) {
    const int f0 = model_.findFrame(l0), f1 = model_.findFrame(l1);
    if (f0 < 0 || f1 < 0)
      throw WorldConfigError(physics_.source + ": self_collision.exclude: no link '" + (f0 < 0 ? l0 : l1) +
                             "' in " + scenario_.urdf_path);
    exclude(static_cast<std::size_t>(model_.frames[static_cast<std::size_t>(f0)].body),
            static_cast<std::size_t>(model_.frames[static_cast<std::size_t>(f1)].body));
  }
}

void BulletWorldPlantImpl::checkInitialSelfCollision(
    const std::vector<btMultiBodyLinkCollider*>& collider_of_body) {
  // The robot must not start interpenetrating itself on a pair that collides (Bullet would push the links
  // apart violently on the first step).
  const std::size_t nb = collider_of_body.size();
  const auto n = static_cast<std::size_t>(filter_.nlinks + 1);
  tm::forwardKinematics(model_, data_, q_);
  for (std::size_t b0 = 0; b0 < nb; ++b0) {
    for (std::size_t b1 = b0 + 1; b1 < nb; ++b1) {
      if (!collider_of_body[b0] || !collider_of_body[b1]) continue;
      const auto i = static_cast<std::size_t>(robot_.mapping.link_of_body[b0] + 1);
      const auto k = static_cast<std::size_t>(robot_.mapping.link_of_body[b1] + 1);
      if (filter_.excluded[i * n + k]) continue;
      for (const auto& p0 : primitives_[b0]) {
        for (const auto& p1 : primitives_[b1]) {
          const auto s0 = detail::makeShape(p0, physics_.collision_margin);
          const auto s1 = detail::makeShape(p1, physics_.collision_margin);
          const double d =
              detail::signedDistance(*s0, detail::toBt(primitiveWorldPose(data_, static_cast<int>(b0), p0)),
                                     *s1, detail::toBt(primitiveWorldPose(data_, static_cast<int>(b1), p1)));
          if (d < -1e-4) {
            std::ostringstream os;
            os << "self-collision: links '" << p0.link << "' and '" << p1.link << "' interpenetrate by " << -d
               << " m in the initial posture (exclude the pair in " << physics_.source
               << " self_collision.exclude, or fix the posture)";
            fail(os.str());
          }
        }
      }
    }
  }
}

void BulletWorldPlantImpl::addJointLimits(btMultiBody* mb) {
  // Joint limits as unilateral constraints (finite limits only).
  for (int j = 0; j < model_.njoints; ++j) {
    const double lo_j = model_.lower_position_limit(j), hi_j = model_.upper_position_limit(j);
    if (!std::isfinite(lo_j) || !std::isfinite(hi_j)) continue;
    auto c = std::make_unique<btMultiBodyJointLimitConstraint>(mb, j, lo_j, hi_j);
    c->setMaxAppliedImpulse(physics_.max_constraint_impulse);
    world_->addMultiBodyConstraint(c.get());
    limits_.push_back(std::move(c));
  }
}

void BulletWorldPlantImpl::applySubstepForces() noexcept {
  btMultiBody* mb = robot_.body.get();
  mb->clearForcesAndTorques();
  for (int j = 0; j < model_.njoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const double qd = mb->getJointVel(j);
    const JointFriction& f = friction_[k];
    const double tau_f = -f.viscous * qd - f.coulomb * std::tanh(qd / physics_.coulomb_velocity);
    mb->addJointTorque(j, motor_torque_[k] + tau_f);
  }
  last_push_force_.setZero();
  if (push_substeps_left_ > 0) {
    // Force at the link origin = force at the link CoM + moment (origin - CoM) x F.
    const btVector3 p = mb->localPosToWorld(push_link_, bt(push_point_local_));
    const btVector3 com = mb->localPosToWorld(push_link_, btVector3(0, 0, 0));
    const btVector3 f = bt(push_force_);
    if (push_link_ < 0) {
      mb->addBaseForce(f);
      mb->addBaseTorque((p - com).cross(f));
    } else {
      mb->addLinkForce(push_link_, f);
      mb->addLinkTorque(push_link_, (p - com).cross(f));
    }
    last_push_force_ = push_force_;
    --push_substeps_left_;
  }
}

void BulletWorldPlantImpl::accumulateContacts() noexcept {
  const int nm = dispatcher_->getNumManifolds();
  for (int m = 0; m < nm; ++m) {
    const btPersistentManifold* man = dispatcher_->getManifoldByIndexInternal(m);
    const btCollisionObject* b0 = man->getBody0();
    const btCollisionObject* b1 = man->getBody1();
    const auto* l0 = btMultiBodyLinkCollider::upcast(b0);
    const auto* l1 = btMultiBodyLinkCollider::upcast(b1);
    if (l0 && l1) continue;  // robot self-contact: internal, not measured
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      const bool robot_is_a = b0 == contact_collider_[c];
      if (!robot_is_a && b1 != contact_collider_[c]) continue;
      for (int i = 0; i < man->getNumContacts(); ++i) {
        const btManifoldPoint& cp = man->getContactPoint(i);
        if (cp.m_appliedImpulse == 0.0 && cp.m_appliedImpulseLateral1 == 0.0 &&
            cp.m_appliedImpulseLateral2 == 0.0)
          continue;
        // The solver applies +impulse along the normal (on B, pointing to A) and the lateral directions to A.
        btVector3 f = cp.m_normalWorldOnB * cp.m_appliedImpulse +
                      cp.m_lateralFrictionDir1 * cp.m_appliedImpulseLateral1 +
                      cp.m_lateralFrictionDir2 * cp.m_appliedImpulseLateral2;
        btVector3 p = cp.getPositionWorldOnA();
        if (!robot_is_a) {
          f = -f;
          p = cp.getPositionWorldOnB();
        }
        impulse_force_[c] += eig(f);
        impulse_moment_[c] += eig(p.cross(f));
        impulse_normal_[c] += cp.m_appliedImpulse;
      }
    }
  }
}

void BulletWorldPlantImpl::step(std::span<const double> torque) noexcept {
  const std::size_t nj = motor_torque_.size();
  for (std::size_t j = 0; j < nj; ++j) {
    const double t = j < torque.size() && std::isfinite(torque[j]) ? torque[j] : 0.0;
    motor_torque_[j] = std::clamp(t, -effort_limits_[j], effort_limits_[j]);
  }
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    impulse_force_[c].setZero();
    impulse_moment_[c].setZero();
    impulse_normal_[c] = 0.0;
  }
  const double dt = physics_.control_period / physics_.substeps;
  for (int s = 0; s < physics_.substeps; ++s) {
    applySubstepForces();
    world_->stepSimulation(dt, 0, dt);  // maxSubSteps = 0: exactly one internal step of dt
    accumulateContacts();
  }
  ++ticks_;
  getMultiBodyState(model_, robot_, q_, v_);
  tm::forwardKinematics(model_, data_, q_, v_);
  updateSensors();
}

void BulletWorldPlantImpl::updateSensors() noexcept {
  const double T = physics_.control_period;
  const SensorNoise& nz = physics_.noise;
  for (int j = 0; j < model_.njoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    readout_.joint_position[k] = q_(model_.jointIdxQ(j)) + noise_(nz.joint_position_noise);
    readout_.joint_velocity[k] = v_(model_.jointIdxV(j)) + noise_(nz.joint_velocity_noise);
    readout_.joint_torque[k] = motor_torque_[k] + noise_(nz.joint_torque_noise);
  }
  // IMU.
  const Isometry3d& X_imu = data_.frame_pose[static_cast<std::size_t>(imu_frame_)];
  const Matrix3d& R = X_imu.linear();
  const tm::Vector6d v_imu = tm::frameVelocity(model_, data_, imu_frame_);
  const Vector3d lin = v_imu.head<3>();
  const Vector3d acc = (lin - imu_velocity_prev_) / T;
  imu_velocity_prev_ = lin;
  Eigen::Quaterniond q_imu(R);
  if (nz.imu.orientation_noise > 0) {
    const Vector3d d(noise_(nz.imu.orientation_noise), noise_(nz.imu.orientation_noise),
                     noise_(nz.imu.orientation_noise));
    const double a = d.norm();
    if (a > 0) q_imu = q_imu * Eigen::Quaterniond(Eigen::AngleAxisd(a, d / a));
  }
  readout_.imu_orientation = quat(q_imu.normalized());
  const ImuNoise& in = nz.imu;
  readout_.imu_angular_velocity =
      vec(R.transpose() * v_imu.tail<3>() + in.gyro_bias +
          Vector3d(noise_(in.gyro_noise), noise_(in.gyro_noise), noise_(in.gyro_noise)));
  readout_.imu_linear_acceleration =
      vec(R.transpose() * (acc - model_.gravity) + in.accel_bias +
          Vector3d(noise_(in.accel_noise), noise_(in.accel_noise), noise_(in.accel_noise)));
  // Contacts.
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const Isometry3d& X = data_.frame_pose[static_cast<std::size_t>(contact_frame_[c])];
    const Vector3d F = impulse_force_[c] / T;
    const Vector3d M = impulse_moment_[c] / T - X.translation().cross(F);  // about the frame origin
    truth_.contact_wrench_world[c] = WrenchReading{vec(F), vec(M)};
    const bool touching = impulse_normal_[c] / T > physics_.contact_force_threshold;
    truth_.in_contact[c] = touching;
    readout_.in_contact[c] = touching;
    const double fs = nz.wrench_force_noise, ts = nz.wrench_torque_noise;
    readout_.contact_wrench[c] =
        WrenchReading{vec(X.linear().transpose() * F + Vector3d(noise_(fs), noise_(fs), noise_(fs))),
                      vec(X.linear().transpose() * M + Vector3d(noise_(ts), noise_(ts), noise_(ts)))};
  }
  // Ground truth.
  truth_.base_position = vec(q_.head<3>());
  truth_.base_orientation = toro::Quat{q_(3), q_(4), q_(5), q_(6)};
  truth_.base_linear_velocity = vec(v_.head<3>());
  truth_.base_angular_velocity = vec(v_.segment<3>(3));
  tm::centerOfMass(model_, data_);
  truth_.com_position = vec(data_.com);
  truth_.com_velocity = vec(data_.com_velocity);
  truth_.external_force = vec(last_push_force_);
}

void BulletWorldPlantImpl::read(SensorReadout& out) const noexcept {
  auto copy = [](const std::vector<double>& from, std::vector<double>& to) {
    std::copy_n(from.begin(), std::min(from.size(), to.size()), to.begin());
  };
  copy(readout_.joint_position, out.joint_position);
  copy(readout_.joint_velocity, out.joint_velocity);
  copy(readout_.joint_torque, out.joint_torque);
  out.imu_orientation = readout_.imu_orientation;
  out.imu_angular_velocity = readout_.imu_angular_velocity;
  out.imu_linear_acceleration = readout_.imu_linear_acceleration;
  out.contact_wrench = readout_.contact_wrench;
  out.in_contact = readout_.in_contact;
}

bool BulletWorldPlantImpl::startPush(const std::string& body, const Vec3& force, double duration) {
  const int f = model_.findFrame(body);
  if (f < 0) return false;
  const Vector3d F(force.x, force.y, force.z);
  if (!F.allFinite() || !std::isfinite(duration) || duration < 0) return false;
  const tm::Frame& frame = model_.frames[static_cast<std::size_t>(f)];
  const auto b = static_cast<std::size_t>(frame.body);
  push_link_ = robot_.mapping.link_of_body[b];
  push_point_local_ = robot_.mapping.com_frame_in_body[b].inverse() * frame.placement.translation();
  push_force_ = F;
  const double dt = physics_.control_period / physics_.substeps;
  push_substeps_left_ = static_cast<std::int64_t>(std::llround(duration / dt));
  return true;
}

std::string BulletWorldPlantImpl::describe() const {
  std::ostringstream os;
  os << "Bullet world (btMultiBody, float64): scenario '" << scenario_.name << "' (" << scenario_.source
     << "), " << model_.njoints << " joints, " << model_.total_mass << " kg, control period "
     << physics_.control_period << " s, " << physics_.substeps << " substeps, at most "
     << physics_.solver_iterations << " solver iterations (residual " << physics_.solver_residual_threshold
     << ")";
  if (placement_.has_wall) os << ", wall at x = " << placement_.wall_x << " m";
  if (placement_.has_chair)
    os << ", seat top " << placement_.seat_top << " m, armrests " << placement_.armrest_top[0] << "/"
       << placement_.armrest_top[1] << " m";
  if (!scenario_.scene.ground.enabled) os << ", no ground";
  if (!overrides_.isDefault()) os << "; world overrides:" << overridesText();
  return os.str();
}

std::string BulletWorldPlantImpl::overridesText() const {
  std::ostringstream os;
  const WorldOverrides& o = overrides_;
  if (o.start_com_dx != 0.0) os << " start CoM x target shifted by " << o.start_com_dx << " m;";
  if (o.mass_scale != 1.0) os << " simulated masses and inertias x " << o.mass_scale << ";";
  if (o.com_offset != Vector3d::Zero())
    os << " simulated body CoMs shifted by (" << o.com_offset.x() << ", " << o.com_offset.y() << ", "
       << o.com_offset.z() << ") m;";
  if (o.ground_friction) os << " ground friction " << *o.ground_friction << ";";
  if (o.sensor_noise_scale) os << " sensor noise " << *o.sensor_noise_scale << " x the reference level;";
  std::string text = os.str();
  if (!text.empty()) text.pop_back();  // the last ';'
  return text;
}

}  // namespace

BulletWorldPlant::~BulletWorldPlant() = default;

int BulletWorldPlant::contactIndex(const std::string& name) {
  for (std::size_t c = 0; c < kNumContacts; ++c)
    if (kContactNames[c] == name) return static_cast<int>(c);
  return -1;
}

std::unique_ptr<BulletWorldPlant> makeBulletWorldPlant(const ScenarioConfig& scenario,
                                                       const PhysicsConfig& physics,
                                                       const WorldOverrides& overrides) {
  return std::make_unique<BulletWorldPlantImpl>(scenario, physics, overrides);
}

}  // namespace toro::sim
