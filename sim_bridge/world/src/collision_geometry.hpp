// Internal: URDF collision primitives per model body, and convex-shape distance queries (GJK/EPA)
// used to place the scene at spawn. Not real-time.
#pragma once

#include <btBulletCollisionCommon.h>

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "toro/model/model.hpp"

namespace toro::sim::detail {

struct Primitive {
  enum class Kind { kBox, kCylinder, kSphere };
  Kind kind = Kind::kBox;
  Eigen::Vector3d dims =
      Eigen::Vector3d::Zero();  // box: full size; cylinder: (radius, length, 0); sphere: (radius, 0, 0)
  Eigen::Isometry3d in_body = Eigen::Isometry3d::Identity();  // shape frame in the model body frame
  std::string link;                                           // URDF link that declares it
};

// Collision primitives of every body (nbodies entries), read with urdfdom. Throws std::runtime_error
// naming the file for meshes or unreadable URDF.
std::vector<std::vector<Primitive>> loadCollisionPrimitives(const std::string& urdf_path,
                                                            const toro::model::Model& model);

// A Bullet convex shape for the primitive (cylinders along z, as in URDF), with `margin` on boxes and
// cylinders (spheres keep their radius as margin).
std::unique_ptr<btConvexShape> makeShape(const Primitive& p, double margin);

btTransform toBt(const Eigen::Isometry3d& X);

// Signed distance between two convex shapes (< 0: penetration depth), by GJK (EPA when overlapping).
double signedDistance(const btConvexShape& a, const btTransform& ta, const btConvexShape& b,
                      const btTransform& tb);

// Lowest z of a primitive posed at X_world.
double lowestPoint(const Primitive& p, const Eigen::Isometry3d& X_world);

}  // namespace toro::sim::detail
