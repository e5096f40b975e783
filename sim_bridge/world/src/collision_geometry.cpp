#include "collision_geometry.hpp"

#include <BulletCollision/NarrowPhaseCollision/btGjkEpaPenetrationDepthSolver.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btPointCollector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <stdexcept>

namespace toro::sim::detail {

std::vector<std::vector<Primitive>> loadCollisionPrimitives(const std::string& urdf_path,
                                                            const toro::model::Model& model) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(urdf_path);
  if (!urdf) throw std::runtime_error(urdf_path + ": cannot parse the URDF for its collision shapes");
  std::vector<std::vector<Primitive>> out(static_cast<std::size_t>(model.nbodies));
  for (const auto& [name, link] : urdf->links_) {
    if (!link || link->collision_array.empty()) continue;
    const int f = model.findFrame(name);
    if (f < 0) throw std::runtime_error(urdf_path + ": link '" + name + "' has no frame in the model");
    const toro::model::Frame& frame = model.frames[static_cast<std::size_t>(f)];
    for (const auto& col : link->collision_array) {
      if (!col || !col->geometry) continue;
      Primitive p;
      p.link = name;
      const urdf::Pose& o = col->origin;
      double qx, qy, qz, qw;
      o.rotation.getQuaternion(qx, qy, qz, qw);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
      X.translation() = Eigen::Vector3d(o.position.x, o.position.y, o.position.z);
      p.in_body = frame.placement * X;
      switch (col->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto* b = static_cast<const urdf::Box*>(col->geometry.get());
          p.kind = Primitive::Kind::kBox;
          p.dims = Eigen::Vector3d(b->dim.x, b->dim.y, b->dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto* c = static_cast<const urdf::Cylinder*>(col->geometry.get());
          p.kind = Primitive::Kind::kCylinder;
          p.dims = Eigen::Vector3d(c->radius, c->length, 0.0);
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto* s = static_cast<const urdf::Sphere*>(col->geometry.get());
          p.kind = Primitive::Kind::kSphere;
          p.dims = Eigen::Vector3d(s->radius, 0.0, 0.0);
          break;
        }
        default:
          throw std::runtime_error(urdf_path + ": link '" + name +
                                   "': only box, cylinder and sphere collision shapes are supported");
      }
      if (!(p.dims.maxCoeff() > 0.0) || !p.dims.allFinite())
        throw std::runtime_error(urdf_path + ": link '" + name + "': collision shape with non-positive size");
      out[static_cast<std::size_t>(frame.body)].push_back(p);
    }
  }
  // urdfdom's link map is ordered by name: deterministic, whatever the file order.
  return out;
}

std::unique_ptr<btConvexShape> makeShape(const Primitive& p, double margin) {
  std::unique_ptr<btConvexShape> s;
  switch (p.kind) {
    case Primitive::Kind::kBox:
      s = std::make_unique<btBoxShape>(btVector3(p.dims.x() / 2, p.dims.y() / 2, p.dims.z() / 2));
      s->setMargin(margin);
      break;
    case Primitive::Kind::kCylinder:
      s = std::make_unique<btCylinderShapeZ>(btVector3(p.dims.x(), p.dims.x(), p.dims.y() / 2));
      s->setMargin(margin);
      break;
    case Primitive::Kind::kSphere:
      s = std::make_unique<btSphereShape>(p.dims.x());
      break;
  }
  return s;
}

btTransform toBt(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  return btTransform(btQuaternion(q.x(), q.y(), q.z(), q.w()),
                     btVector3(X.translation().x(), X.translation().y(), X.translation().z()));
}

double signedDistance(const btConvexShape& a, const btTransform& ta, const btConvexShape& b,
                      const btTransform& tb) {
  btVoronoiSimplexSolver simplex;
  btGjkEpaPenetrationDepthSolver epa;
  btGjkPairDetector gjk(&a, &b, &simplex, &epa);
  btGjkPairDetector::ClosestPointInput in;
  in.m_transformA = ta;
  in.m_transformB = tb;
  btPointCollector out;
  gjk.getClosestPoints(in, out, nullptr);
  return out.m_hasResult ? out.m_distance : 1e9;
}

double lowestPoint(const Primitive& p, const Eigen::Isometry3d& X) {
  const double cz = X.translation().z();
  switch (p.kind) {
    case Primitive::Kind::kBox: {
      const Eigen::Vector3d h = p.dims / 2;
      const Eigen::Matrix3d& R = X.linear();
      return cz - (std::abs(R(2, 0)) * h.x() + std::abs(R(2, 1)) * h.y() + std::abs(R(2, 2)) * h.z());
    }
    case Primitive::Kind::kCylinder: {
      const double az = X.linear()(2, 2);  // z component of the cylinder axis
      return cz - std::abs(az) * p.dims.y() / 2 - p.dims.x() * std::sqrt(std::max(0.0, 1.0 - az * az));
    }
    case Primitive::Kind::kSphere:
      return cz - p.dims.x();
  }
  return cz;
}

}  // namespace toro::sim::detail
