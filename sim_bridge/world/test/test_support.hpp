// Test/benchmark helpers for toro_sim_world: shipped configs and a joint PD + gravity-compensation
// controller that holds a posture (the controller lives in the tests, never in the plant).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "toro/sim/bullet_world_plant.hpp"

namespace toro::sim::test {

ScenarioConfig shippedScenario(const std::string& name);
PhysicsConfig shippedPhysics();

// tau = Kp (q_ref - q) - Kd q̇ + τ_g, clamped by the plant. τ_g: the joint part of the generalized gravity,
// with the base part of the gravity wrench carried by `support_frames` (6-D for sole frames, 3-D point
// forces otherwise) by the minimum-norm contact forces F: J_b^T F = g_b, τ_g = g_j - J_j^T F. With no
// support frames, τ_g = g_j (the base-fixed gravity torques).
// Gains: Kp_j = min(kp_per_effort * effort_j, 250² m_j), Kd_j = 2 ζ sqrt(Kp_j m_j), m_j = 1 / (M⁻¹)_jj the
// articulated inertia of joint j at q_ref (M: joint-space inertia with the floating base).
// A support in the gravity distribution: a sole frame (6-D, moments cost 100x) or a point (3-D); a point
// with a `normal` has its tangential force components cost 100x (a hand pushing on a wall).
struct Support {
  std::string frame;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

class PostureHoldController {
 public:
  PostureHoldController(const toro::model::Model& model, const Eigen::VectorXd& q_ref,
                        std::vector<Support> supports, double kp_per_effort = 20.0, double zeta = 0.7);
  // q (nq), v (nv) -> tau (njoints).
  void compute(const Eigen::VectorXd& q, const Eigen::VectorXd& v, std::vector<double>& tau);

 private:
  const toro::model::Model& model_;
  toro::model::Data data_;
  Eigen::VectorXd q_ref_, kp_, kd_;
  std::vector<int> frames_;
  std::vector<bool> six_d_;
  std::vector<Eigen::Vector3d> normals_;
};

// Total mechanical energy (kinetic + potential w.r.t. z = 0, with model.gravity) of state (q, v).
double totalEnergy(const toro::model::Model& model, toro::model::Data& data, const Eigen::VectorXd& q,
                   const Eigen::VectorXd& v);

}  // namespace toro::sim::test
