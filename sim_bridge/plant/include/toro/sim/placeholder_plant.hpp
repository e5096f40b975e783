#pragma once
// PLACEHOLDER plant: 27 independent joints, each a unit inertia with viscous friction, integrated with
// semi-implicit Euler; fixed base, no contacts, no gravity, no Bullet. It exists only so the distributed
// tick chain can run before the Bullet simulation bridge lands (issue 4), and it says so in every log.
// Nothing about the humanoid's behaviour may be concluded from it.
#include <vector>

#include "toro/sim/plant.hpp"

namespace toro::sim {

class PlaceholderJointPlant final : public Plant {
 public:
  struct Config {
    double period = 0.001;      // [s]
    double inertia = 1.0;       // [kg m^2] per joint
    double viscous = 0.5;       // [N m s/rad]
    double effort_limit = 50.0; // [N m], all joints
  };
  explicit PlaceholderJointPlant(const Config& config);

  std::size_t numJoints() const noexcept override { return kNumJoints; }
  std::span<const double> effortLimits() const noexcept override { return effort_limits_; }
  double time() const noexcept override { return time_; }
  double period() const noexcept override { return config_.period; }
  void step(std::span<const double> torque) noexcept override;
  void read(SensorReadout& out) const noexcept override;
  std::string describe() const override;
  /// Sets the joint state (tests and scenario start).
  void setState(std::span<const double> q, std::span<const double> qd);

 private:
  Config config_;
  std::vector<double> effort_limits_, q_, qd_, tau_;
  double time_ = 0.0;
};

}  // namespace toro::sim
