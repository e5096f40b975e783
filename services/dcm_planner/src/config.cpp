
#include "toro/core/params.hpp"
#include "toro/dcm_planner/planner.hpp"

namespace toro::planning {
namespace {

using core::Param;
using core::Range;
using core::Unit;
namespace units = core::units;

constexpr Unit kAcceleration{"m/s^2"};
constexpr Unit kStiffnessGain{"1/s^2"};

// The `standup:` section (services/dcm_planner/config/wall.yaml documents every key).
void parseStandUp(const Param& n, PlannerConfig& c) {
  StandUpConfig& u = c.standup;
  u.enabled = true;
  n.allowOnly({"start_time", "mass", "push", "switch", "detach", "rise", "cam", "standing"});
  if (!c.contacts[2] && !c.contacts[3]) {
    n.fail("a stand-up needs the hands in the contact set (contacts: r_hand, l_hand)");
  }
  u.start_time = n.at("start_time").number(Range::closed(-1.0, 3600.0), units::kSecond);
  u.mass = n.at("mass").number(Range::closed(1.0, 500.0), units::kKilogram);

  auto section = [&](const char* name, std::initializer_list<std::string_view> keys) {
    const Param s = n.at(name);
    s.allowOnly(keys);
    return s;
  };

  const Param push = section(
      "push", {"acceleration", "ramp_time", "saturation_tolerance", "saturation_ticks", "max_duration"});
  u.push_acceleration = push.at("acceleration").number(Range::openClosed(0.0, 50.0), kAcceleration);
  u.push_ramp_time = push.at("ramp_time").number(Range::openClosed(0.0, 10.0), units::kSecond);
  u.saturation_tolerance =
      push.at("saturation_tolerance").number(Range::openClosed(0.0, 50.0), kAcceleration);
  u.saturation_ticks = static_cast<int>(push.at("saturation_ticks").integer(1, 10000));
  u.push_max_duration = push.at("max_duration").number(Range::openClosed(0.0, 10.0), units::kSecond);

  const Param sw = section("switch", {"mode", "horizon", "fixed_time"});
  u.switch_mode = sw.at("mode").choice<SwitchMode>(
      {{"dcm", SwitchMode::kDcmCondition}, {"fixed_time", SwitchMode::kFixedTime}});
  u.horizon = sw.at("horizon").number(Range::openClosed(0.0, 10.0), units::kSecond);
  u.fixed_switch_time = sw.at("fixed_time").number(Range::openClosed(0.0, 10.0), units::kSecond);
  if (u.fixed_switch_time >= u.push_max_duration) {
    sw.at("fixed_time").fail("must be below standup.push.max_duration");
  }

  const Param det = section("detach", {"elbow_threshold_deg", "arm_posture_deg", "arm_time"});
  u.elbow_threshold = det.at("elbow_threshold_deg").number(Range::closed(0.0, 180.0), units::kDegree);
  const Param arm = det.at("arm_posture_deg");
  if (!arm.isList() || arm.items().size() != 6) {
    arm.fail("expected 6 angles [deg]: shoulder pitch, roll, yaw, elbow, wrist yaw, wrist roll");
  }
  const auto posture = arm.numbers<6>(Range::closed(-180.0, 180.0), units::kDegree);
  for (std::size_t k = 0; k < 6; ++k) u.arm_posture[k] = posture[k];
  u.arm_time = det.at("arm_time").number(Range::openClosed(0.0, 10.0), units::kSecond);

  const Param rise = section("rise", {"duration", "min_height", "max_height", "upright_time"});
  u.rise_duration = rise.at("duration").number(Range::openClosed(0.0, 10.0), units::kSecond);
  u.min_height = rise.at("min_height").number(Range::openClosed(0.0, 2.0), units::kMeter);
  u.max_height = rise.at("max_height").number(Range::openClosed(0.0, 2.0), units::kMeter);
  if (!(u.min_height < u.max_height)) rise.at("max_height").fail("must exceed min_height");
  u.upright_time = rise.at("upright_time").number(Range::openClosed(0.0, 10.0), units::kSecond);

  const Param cam = section("cam", {"x_cor", "x_off", "x_th", "kd", "kp"});
  u.cam.x_cor = cam.at("x_cor").number(Range::openClosed(0.0, 1.0), units::kMeter);
  u.cam.x_off = cam.at("x_off").number(Range::closed(0.0, 1.0), units::kMeter);
  u.cam.x_th = cam.at("x_th").number(Range::openClosed(0.0, 1.0), units::kMeter);
  u.cam.kd = cam.at("kd").number(Range::openClosed(0.0, 1000.0), units::kPerSecond);
  u.cam.kp = cam.at("kp").number(Range::openClosed(0.0, 100000.0), kStiffnessGain);
  if (!(u.cam.x_th < u.cam.x_cor - u.cam.x_off)) {
    cam.at("x_th").fail("must be below x_cor - x_off (the three regions of (20)-(21))");
  }

  const Param st = section("standing", {"xy_tolerance", "max_speed"});
  u.standing_xy_tolerance = st.at("xy_tolerance").number(Range::openClosed(0.0, 1.0), units::kMeter);
  u.standing_max_speed = st.at("max_speed").number(Range::openClosed(0.0, 10.0), core::Unit{"m/s"});
}

}  // namespace

PlannerConfig PlannerConfig::fromParams(const core::Param& root) {
  root.allowOnly({"version", "scenario", "contacts", "stand", "standup"});
  PlannerConfig c;
  c.source = root.file();
  root.at("version").integer(1, 1);
  c.scenario = root.at("scenario").text();
  if (c.scenario.empty()) root.at("scenario").fail("must not be empty");

  const Param contacts = root.at("contacts");
  if (!contacts.isList()) contacts.fail("expected a list of contact names");
  c.contacts = {};
  for (const Param& item : contacts.items()) {
    const std::string name = item.text();
    std::size_t idx = kNumContacts;
    for (std::size_t k = 0; k < kNumContacts; ++k) {
      if (kContactNames[k] == name) idx = k;
    }
    if (idx == kNumContacts) item.fail("unknown contact '" + name + "' (r_sole, l_sole, r_hand, l_hand)");
    if (c.contacts[idx]) item.fail("contact '" + name + "' listed twice");
    c.contacts[idx] = true;
  }
  if (!c.contacts[0] || !c.contacts[1]) {
    contacts.fail("both soles (r_sole, l_sole) must be in the contact set of a standing phase");
  }

  const Param stand = root.at("stand");
  stand.requireMap();
  c.stand_mode = stand.at("mode").choice<StandMode>(
      {{"transition", StandMode::kTransition}, {"hold", StandMode::kHold}});
  if (c.stand_mode == StandMode::kTransition) {
    stand.allowOnly({"mode", "target_xy", "target_height", "transition_time"});
    const auto xy = stand.at("target_xy").numbers<2>(Range::closed(-2.0, 2.0), units::kMeter);
    c.target_x = xy[0];
    c.target_y = xy[1];
    c.target_height = stand.at("target_height").number(Range::closed(0.0, 2.0), units::kMeter);
    c.transition_time = stand.at("transition_time").number(Range::openClosed(0.0, 60.0), units::kSecond);
  } else {
    stand.allowOnly({"mode"});
  }
  if (const Param standup = root.find("standup")) parseStandUp(standup, c);
  return c;
}

}  // namespace toro::planning
