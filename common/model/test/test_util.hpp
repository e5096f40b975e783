// Shared helpers for the toro_model tests.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <filesystem>
#include <random>

#include "random_urdf.hpp"
#include "toro/model/model.hpp"

namespace toro::model::testing {

inline Eigen::VectorXd randomConfiguration(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd q = neutral(model);
  if (model.base_type == BaseType::kFloating) {
    q.head<3>() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    Eigen::Vector4d quat(u(rng), u(rng), u(rng), u(rng));
    q.segment<4>(3) = quat.normalized();
  }
  for (int j = 0; j < model.njoints; ++j) {
    const double lo = std::max(-2.0, model.lower_position_limit(j));
    const double hi = std::min(2.0, model.upper_position_limit(j));
    q(model.jointIdxQ(j)) = lo + (hi - lo) * 0.5 * (u(rng) + 1.0);
  }
  return q;
}

inline Eigen::VectorXd randomVector(int n, std::mt19937& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = scale * u(rng);
  return v;
}

// Rotation-vector difference log(R1 R0ᵀ) (world axes).
inline Eigen::Vector3d rotationLog(const Eigen::Matrix3d& R1, const Eigen::Matrix3d& R0) {
  const Eigen::AngleAxisd aa(R1 * R0.transpose());
  return aa.angle() * aa.axis();
}

inline bool toroUrdfExists() {
  return std::filesystem::exists(toroUrdfPath());
}

// The models every property test runs on: random trees (floating and fixed base) and toro.urdf when
// present.
struct NamedModel {
  std::string name;
  Model model;
};
inline std::vector<NamedModel> testModels(int n_random = 6) {
  std::vector<NamedModel> out;
  for (int s = 0; s < n_random; ++s) {
    const std::uint32_t seed = 1000u + static_cast<std::uint32_t>(s);
    const BaseType base = s % 3 == 2 ? BaseType::kFixed : BaseType::kFloating;
    out.push_back({"random_" + std::to_string(seed) + (base == BaseType::kFixed ? "_fixed" : "_floating"),
                   loadModelFromUrdfString(randomTreeUrdf(seed), base, "random_" + std::to_string(seed))});
  }
  if (toroUrdfExists()) out.push_back({"toro", loadModelFromUrdfFile(toroUrdfPath())});
  return out;
}

}  // namespace toro::model::testing
