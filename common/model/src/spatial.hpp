// Internal spatial-algebra helpers. All spatial vectors are in world Plücker coordinates (origin at
// the world origin, world axes) and ordered (linear; angular).
#pragma once

#include "toro/model/model.hpp"

namespace toro::model::detail {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

// Motion cross product v ×m u (Featherstone crm, (linear; angular) order).
inline Vector6d crossMotion(const Vector6d& v, const Vector6d& u) {
  Vector6d r;
  r.head<3>() = v.tail<3>().cross(u.head<3>()) + v.head<3>().cross(u.tail<3>());
  r.tail<3>() = v.tail<3>().cross(u.tail<3>());
  return r;
}
// Force cross product v ×* f (Featherstone crf).
inline Vector6d crossForce(const Vector6d& v, const Vector6d& f) {
  Vector6d r;
  r.head<3>() = v.tail<3>().cross(f.head<3>());
  r.tail<3>() = v.tail<3>().cross(f.tail<3>()) + v.head<3>().cross(f.head<3>());
  return r;
}
// Matrix of u -> v ×m u.
inline Matrix6d crmMatrix(const Vector6d& v) {
  Matrix6d m = Matrix6d::Zero();
  m.topLeftCorner<3, 3>() = skew(v.tail<3>());
  m.topRightCorner<3, 3>() = skew(v.head<3>());
  m.bottomRightCorner<3, 3>() = skew(v.tail<3>());
  return m;
}
// Matrix of f -> v ×* f  (= -crmMatrix(v)ᵀ).
inline Matrix6d crfMatrix(const Vector6d& v) {
  Matrix6d m = Matrix6d::Zero();
  m.topLeftCorner<3, 3>() = skew(v.tail<3>());
  m.bottomLeftCorner<3, 3>() = skew(v.head<3>());
  m.bottomRightCorner<3, 3>() = skew(v.tail<3>());
  return m;
}
// Matrix of u -> u ×* f (f fixed): Featherstone's "×̄*" operator.
inline Matrix6d crfBarMatrix(const Vector6d& f) {
  Matrix6d m = Matrix6d::Zero();
  m.topRightCorner<3, 3>() = -skew(f.head<3>());
  m.bottomLeftCorner<3, 3>() = -skew(f.head<3>());
  m.bottomRightCorner<3, 3>() = -skew(f.tail<3>());
  return m;
}

// Spatial inertia about the world origin of mass m with CoM c and rotational inertia Ic about the CoM
// (world axes).
inline void spatialInertia(double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& Ic, Matrix6d& I) {
  const Eigen::Matrix3d cx = skew(c);
  I.topLeftCorner<3, 3>() = m * Eigen::Matrix3d::Identity();
  I.topRightCorner<3, 3>() = -m * cx;
  I.bottomLeftCorner<3, 3>() = m * cx;
  I.bottomRightCorner<3, 3>() = Ic - m * cx * cx;
}

// Shift a force/momentum (about the world origin) to be taken about point x: torque' = torque - x × force.
inline Vector6d forceAbout(const Vector6d& f, const Eigen::Vector3d& x) {
  Vector6d r;
  r.head<3>() = f.head<3>();
  r.tail<3>() = f.tail<3>() - x.cross(f.head<3>());
  return r;
}
// Velocity-like shift: linear part of a motion vector at point x.
inline Vector6d motionAt(const Vector6d& v, const Eigen::Vector3d& x) {
  Vector6d r;
  r.head<3>() = v.head<3>() + v.tail<3>().cross(x);
  r.tail<3>() = v.tail<3>();
  return r;
}

// Composite (subtree) inertias from the bodies' world inertias, leaves to root (crba and the centroidal
// map both start from them).
inline void compositeInertias(const Model& model, Data& data) {
  for (int b = 0; b < model.nbodies; ++b) {
    data.composite_inertia[static_cast<size_t>(b)] = data.body_inertia_world[static_cast<size_t>(b)];
  }
  for (int b = model.nbodies - 1; b > 0; --b) {
    const auto k = static_cast<size_t>(b);
    data.composite_inertia[static_cast<size_t>(model.parent[k])] += data.composite_inertia[k];
  }
}

}  // namespace toro::model::detail
