#pragma once
// Conversions between generated IDL value types and the plain types of the algorithm libraries.
// All real-time safe (no allocation).
#include "toro/core/types.hpp"
#include "toro/dds/types.hpp"

namespace toro::node {

inline Vec3 toVec3(const msg::Vector3& v) noexcept { return {v.x(), v.y(), v.z()}; }
inline Quat toQuat(const msg::Quaternion& q) noexcept { return {q.x(), q.y(), q.z(), q.w()}; }
inline void set(msg::Vector3& out, const Vec3& v) noexcept {
  out.x(v.x);
  out.y(v.y);
  out.z(v.z);
}
inline void set(msg::Quaternion& out, const Quat& q) noexcept {
  out.x(q.x);
  out.y(q.y);
  out.z(q.z);
  out.w(q.w);
}

}  // namespace toro::node
