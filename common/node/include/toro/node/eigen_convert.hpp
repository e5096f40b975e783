#pragma once
// Conversions between the generated IDL value types and Eigen, for the nodes whose libraries work on
// Eigen (wbc, cam_optimizer): the one EstimatedState -> model state (q, v) conversion lives here. All
// real-time safe (no allocation: the caller sizes q and v at start-up).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "toro/dds/types.hpp"

namespace toro::node {

inline Eigen::Vector3d toEigen(const msg::Vector3& v) noexcept {
  return {v.x(), v.y(), v.z()};
}
/// Hamilton quaternion; msg order (x, y, z, w), Eigen's constructor (w, x, y, z).
inline Eigen::Quaterniond toEigen(const msg::Quaternion& q) noexcept {
  return {q.w(), q.x(), q.y(), q.z()};
}
inline void set(msg::Vector3& out, const Eigen::Vector3d& v) noexcept {
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
}
inline void set(msg::Quaternion& out, const Eigen::Quaterniond& q) noexcept {
  out.x(q.x());
  out.y(q.y());
  out.z(q.z());
  out.w(q.w());
}

/// The estimate as the model's state: q (7 + n) = [base position, base quaternion x y z w, joints],
/// v (6 + n) = [base linear velocity (world), base angular velocity (world), joint rates]. Returns false
/// (q, v untouched) when the estimate's joint sequences do not have n = q.size() - 7 entries.
inline bool toModelState(const msg::EstimatedState& e, Eigen::Ref<Eigen::VectorXd> q,
                         Eigen::Ref<Eigen::VectorXd> v) noexcept {
  const auto n = static_cast<std::size_t>(q.size() - 7);
  if (e.joint_position().size() != n || e.joint_velocity().size() != n ||
      static_cast<std::size_t>(v.size()) != n + 6) {
    return false;
  }
  q.head<3>() = toEigen(e.base_position());
  const auto& b = e.base_orientation();
  q[3] = b.x();
  q[4] = b.y();
  q[5] = b.z();
  q[6] = b.w();
  v.head<3>() = toEigen(e.base_linear_velocity());
  v.segment<3>(3) = toEigen(e.base_angular_velocity());
  for (std::size_t j = 0; j < n; ++j) {
    q[static_cast<Eigen::Index>(7 + j)] = e.joint_position()[j];
    v[static_cast<Eigen::Index>(6 + j)] = e.joint_velocity()[j];
  }
  return true;
}

}  // namespace toro::node
