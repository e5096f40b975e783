#pragma once
// Plain value types shared by the DDS-free algorithm libraries (the IDL has its own generated twins;
// nodes convert at the boundary).
namespace toro {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
/// Unit quaternion (x, y, z, w), Hamilton convention.
struct Quat {
  double x = 0, y = 0, z = 0, w = 1;
};
/// (force; torque).
struct Wrench {
  Vec3 force, torque;
};

/// v rotated by the unit quaternion q (q v q*). Real-time safe.
inline Vec3 rotate(const Quat& q, const Vec3& v) noexcept {
  // t = 2 (q_v x v); v' = v + w t + q_v x t
  const double tx = 2.0 * (q.y * v.z - q.z * v.y);
  const double ty = 2.0 * (q.z * v.x - q.x * v.z);
  const double tz = 2.0 * (q.x * v.y - q.y * v.x);
  return Vec3{v.x + q.w * tx + (q.y * tz - q.z * ty), v.y + q.w * ty + (q.z * tx - q.x * tz),
              v.z + q.w * tz + (q.x * ty - q.y * tx)};
}

}  // namespace toro
