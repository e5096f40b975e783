// Test support: random tree-shaped URDFs (random axes, offsets, inertias, branching).
#pragma once

#include <cstdint>
#include <string>

namespace toro::model::testing {

struct RandomUrdfOptions {
  int min_joints = 10;
  int max_joints = 30;
  double fixed_fraction = 0.1;      // share of joints emitted as "fixed" (merged bodies)
  double prismatic_fraction = 0.1;  // share of movable joints that are prismatic
  double continuous_fraction = 0.1;
  bool massless_fixed_leaves = true;  // fixed children without <inertial> (sensor-like frames)
};

// Deterministic for a given seed. Links are "link0" (root) ... ; joints "joint<i>".
std::string randomTreeUrdf(std::uint32_t seed, const RandomUrdfOptions& options = {});

// Same tree, but with the named joint indices turned into fixed joints (for merge tests).
std::string randomTreeUrdfWithFixed(std::uint32_t seed, const std::string& fixed_joint_names_csv,
                                    const RandomUrdfOptions& options = {});

// Path of the project's robot URDF (may not exist).
std::string toroUrdfPath();

}  // namespace toro::model::testing
