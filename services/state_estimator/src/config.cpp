#include "toro/state_estimator/config.hpp"

namespace toro::estimation {
namespace {

using core::Param;
using core::Range;
namespace units = core::units;

}  // namespace

EstimatorConfig EstimatorConfig::fromParams(const core::Param& root) {
  root.allowOnly({"version", "period", "max_time_step", "contacts", "base_filter", "com_observer", "dcm"});

  EstimatorConfig c;
  c.source = root.file();
  root.at("version").integer(1, 1);  // only version 1 exists
  c.period = root.at("period").number(Range::closed(1e-5, 0.1), units::kSecond);
  c.max_time_step = root.at("max_time_step").number(Range::closed(c.period, 1.0), units::kSecond);

  const Param contacts = root.at("contacts");
  contacts.allowOnly(std::vector<std::string>(kContactNames.begin(), kContactNames.end()));
  for (std::size_t i = 0; i < kNumContacts; ++i) {
    const Param n = contacts.at(kContactNames[i]);
    n.allowOnly({"on_force", "off_force"});
    c.contacts[i].off_force = n.at("off_force").number(Range::closed(0.0, 1e5), units::kNewton);
    c.contacts[i].on_force =
        n.at("on_force").number(Range::openClosed(c.contacts[i].off_force, 1e5), units::kNewton);
  }

  // An explicit-Euler correction gain K is stable (no overshoot) only while K * period < 1.
  const Range gain = Range::openClosed(0.0, 0.5 / c.period);
  const Param base = root.at("base_filter");
  base.allowOnly({"position_gain", "velocity_gain", "use_imu_acceleration", "min_foot_weight",
                  "align_yaw_to_feet", "sole_half_length", "sole_half_width"});
  c.base_position_gain = base.at("position_gain").number(gain, units::kPerSecond);
  c.base_velocity_gain = base.at("velocity_gain").number(gain, units::kPerSecond);
  c.use_imu_acceleration = base.at("use_imu_acceleration").boolean();
  c.min_foot_weight = base.at("min_foot_weight").number(Range::openClosed(0.0, 1e4), units::kNewton);
  c.align_yaw_to_feet = base.at("align_yaw_to_feet").boolean();
  c.sole_half_length = base.at("sole_half_length").number(Range::openClosed(0.0, 0.5), units::kMeter);
  c.sole_half_width = base.at("sole_half_width").number(Range::openClosed(0.0, 0.5), units::kMeter);

  const Param obs = root.at("com_observer");
  obs.allowOnly({"kd", "kp", "acceleration"});
  c.observer_kd = obs.at("kd").number(gain, units::kPerSecond);
  c.observer_kp = obs.at("kp").number(gain, units::kPerSecond);
  c.observer_acceleration = obs.at("acceleration")
                                .choice<EstimatorConfig::ComAcceleration>(
                                    {{"controller", EstimatorConfig::ComAcceleration::kController},
                                     {"contact_sensors", EstimatorConfig::ComAcceleration::kContactSensors}});

  const Param dcm = root.at("dcm");
  dcm.allowOnly({"com_height"});
  c.com_height = dcm.at("com_height").number(Range::closed(0.0, 3.0), units::kMeter);
  return c;
}

}  // namespace toro::estimation
