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

// The step of the central differences the property tests check derivatives with.
constexpr double kFdStep = 1e-6;

// The two ends of a central difference along v: q(±step) = integrate(q, v, ±step).
struct CentralPoints {
  Eigen::VectorXd plus, minus;
};
inline CentralPoints centralPoints(const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                   double step = kFdStep) {
  CentralPoints out{Eigen::VectorXd(model.nq), Eigen::VectorXd(model.nq)};
  integrate(model, q, v, step, out.plus);
  integrate(model, q, v, -step, out.minus);
  return out;
}

// Forward kinematics (positions only) at the two ends of the central difference along v, into `plus`
// and `minus`.
inline void kinematicsAtCentralPoints(const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                      Data& plus, Data& minus) {
  const CentralPoints at = centralPoints(model, q, v);
  forwardKinematics(model, plus, at.plus);
  forwardKinematics(model, minus, at.minus);
}

// v̇ = M⁻¹(τ - h) at the state (q, v), with the forward kinematics, CRBA and nonlinear effects it needs.
inline Eigen::VectorXd forwardDynamicsAt(const Model& model, Data& data, const Eigen::VectorXd& q,
                                         const Eigen::VectorXd& v, const Eigen::VectorXd& tau) {
  forwardKinematics(model, data, q, v);
  crba(model, data);
  nonLinearEffects(model, data);
  return forwardDynamics(model, data, tau);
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

// The fixture of the property tests: the test models and a random generator seeded with `Seed`.
template <std::uint32_t Seed>
class ModelPropertyTest : public ::testing::Test {
 protected:
  std::vector<NamedModel> models = testModels();
  std::mt19937 rng{Seed};

  // Calls check(model, q, v) at `trials` random states of every test model (q, then v drawn from rng),
  // with the model's name in the trace.
  template <class Check>
  void forRandomStates(Check&& check, int trials = 5) {
    for (const auto& [name, model] : models) {
      SCOPED_TRACE(name);
      for (int trial = 0; trial < trials; ++trial) {
        const Eigen::VectorXd q = randomConfiguration(model, rng);
        const Eigen::VectorXd v = randomVector(model.nv, rng);
        check(model, q, v);
      }
    }
  }
};

}  // namespace toro::model::testing
