#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "toro/dcm_planner/planner.hpp"

namespace toro::planning {
namespace {

class YamlReader {
 public:
  explicit YamlReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const YAML::Node& node, const std::string& what) const {
    std::ostringstream os;
    os << source_ << ": " << (key.empty() ? "<document>" : key);
    if (node.IsDefined() && node.Mark().line >= 0) os << " (line " << node.Mark().line + 1 << ")";
    os << ": " << what;
    throw ConfigError(os.str());
  }

  void onlyKeys(const YAML::Node& node, const std::string& key, const std::set<std::string>& allowed) const {
    if (!node.IsMap()) fail(key, node, "expected a mapping");
    for (const auto& kv : node) {
      const std::string k = kv.first.as<std::string>();
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(join(key, k), kv.first, "unknown key (allowed here: " + list + ")");
      }
    }
  }

  YAML::Node required(const YAML::Node& parent, const std::string& parent_key,
                      const std::string& name) const {
    const YAML::Node n = parent[name];
    if (!n) fail(join(parent_key, name), parent, "missing required key");
    return n;
  }

  double number(const YAML::Node& n, const std::string& key, double lo, double hi, bool lo_open) const {
    if (!n.IsScalar()) fail(key, n, "expected a number");
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, n, "expected a number, got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(key, n, "must be finite (got " + n.Scalar() + ")");
    if ((lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi)) {
      std::ostringstream os;
      os << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "] (got " << n.Scalar() << ")";
      fail(key, n, os.str());
    }
    return v;
  }

  std::string text(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, n, "expected a string");
    return n.Scalar();
  }

  static std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

 private:
  std::string source_;
};

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// The `standup:` section (services/dcm_planner/config/wall.yaml documents every key).
void parseStandUp(const YamlReader& r, const YAML::Node& n, PlannerConfig& c) {
  StandUpConfig& u = c.standup;
  u.enabled = true;
  r.onlyKeys(n, "standup", {"start_time", "mass", "push", "switch", "detach", "rise", "cam", "standing"});
  if (!c.contacts[2] && !c.contacts[3]) {
    r.fail("standup", n, "a stand-up needs the hands in the contact set (contacts: r_hand, l_hand)");
  }
  u.start_time = r.number(r.required(n, "standup", "start_time"), "standup.start_time", -1.0, 3600.0, false);
  u.mass = r.number(r.required(n, "standup", "mass"), "standup.mass", 1.0, 500.0, false);

  auto section = [&](const char* name, const std::set<std::string>& keys) {
    const std::string key = std::string("standup.") + name;
    const YAML::Node s = r.required(n, "standup", name);
    r.onlyKeys(s, key, keys);
    return s;
  };
  auto num = [&](const YAML::Node& s, const std::string& sec, const char* k, double lo, double hi,
                 bool open) {
    return r.number(r.required(s, "standup." + sec, k), "standup." + sec + "." + k, lo, hi, open);
  };

  const YAML::Node push = section(
      "push", {"acceleration", "ramp_time", "saturation_tolerance", "saturation_ticks", "max_duration"});
  u.push_acceleration = num(push, "push", "acceleration", 0.0, 50.0, true);
  u.push_ramp_time = num(push, "push", "ramp_time", 0.0, 10.0, true);
  u.saturation_tolerance = num(push, "push", "saturation_tolerance", 0.0, 50.0, true);
  u.saturation_ticks = static_cast<int>(num(push, "push", "saturation_ticks", 1.0, 10000.0, false));
  u.push_max_duration = num(push, "push", "max_duration", 0.0, 10.0, true);

  const YAML::Node sw = section("switch", {"mode", "horizon", "fixed_time"});
  const std::string mode = r.text(r.required(sw, "standup.switch", "mode"), "standup.switch.mode");
  if (mode == "dcm") {
    u.switch_mode = SwitchMode::kDcmCondition;
  } else if (mode == "fixed_time") {
    u.switch_mode = SwitchMode::kFixedTime;
  } else {
    r.fail("standup.switch.mode", sw["mode"], "expected 'dcm' or 'fixed_time' (got '" + mode + "')");
  }
  u.horizon = num(sw, "switch", "horizon", 0.0, 10.0, true);
  u.fixed_switch_time = num(sw, "switch", "fixed_time", 0.0, 10.0, true);
  if (u.fixed_switch_time >= u.push_max_duration) {
    r.fail("standup.switch.fixed_time", sw["fixed_time"], "must be below standup.push.max_duration");
  }

  const YAML::Node det = section("detach", {"elbow_threshold_deg", "arm_posture_deg", "arm_time"});
  u.elbow_threshold = kDeg * num(det, "detach", "elbow_threshold_deg", 0.0, 180.0, false);
  const YAML::Node arm = r.required(det, "standup.detach", "arm_posture_deg");
  if (!arm.IsSequence() || arm.size() != 6) {
    r.fail("standup.detach.arm_posture_deg", arm,
           "expected 6 angles [deg]: shoulder pitch, roll, yaw, elbow, wrist yaw, wrist roll");
  }
  for (std::size_t k = 0; k < 6; ++k) {
    u.arm_posture[k] = kDeg * r.number(arm[k], "standup.detach.arm_posture_deg[" + std::to_string(k) + "]",
                                       -180.0, 180.0, false);
  }
  u.arm_time = num(det, "detach", "arm_time", 0.0, 10.0, true);

  const YAML::Node rise = section("rise", {"duration", "min_height", "max_height", "upright_time"});
  u.rise_duration = num(rise, "rise", "duration", 0.0, 10.0, true);
  u.min_height = num(rise, "rise", "min_height", 0.0, 2.0, true);
  u.max_height = num(rise, "rise", "max_height", 0.0, 2.0, true);
  if (!(u.min_height < u.max_height))
    r.fail("standup.rise.max_height", rise["max_height"], "must exceed min_height");
  u.upright_time = num(rise, "rise", "upright_time", 0.0, 10.0, true);

  const YAML::Node cam = section("cam", {"x_cor", "x_off", "x_th", "kd", "kp"});
  u.cam.x_cor = num(cam, "cam", "x_cor", 0.0, 1.0, true);
  u.cam.x_off = num(cam, "cam", "x_off", 0.0, 1.0, false);
  u.cam.x_th = num(cam, "cam", "x_th", 0.0, 1.0, true);
  u.cam.kd = num(cam, "cam", "kd", 0.0, 1000.0, true);
  u.cam.kp = num(cam, "cam", "kp", 0.0, 100000.0, true);
  if (!(u.cam.x_th < u.cam.x_cor - u.cam.x_off)) {
    r.fail("standup.cam.x_th", cam["x_th"], "must be below x_cor - x_off (the three regions of (20)-(21))");
  }

  const YAML::Node st = section("standing", {"xy_tolerance", "max_speed"});
  u.standing_xy_tolerance = num(st, "standing", "xy_tolerance", 0.0, 1.0, true);
  u.standing_max_speed = num(st, "standing", "max_speed", 0.0, 10.0, true);
}

}  // namespace

std::string scenarioName(const std::string& scenario_option) {
  const std::filesystem::path p(scenario_option);
  if (p.has_extension() || scenario_option.find('/') != std::string::npos) return p.stem().string();
  return scenario_option;
}

PlannerConfig parsePlannerConfig(const std::string& yaml_text, const std::string& source_name) {
  const YamlReader r(source_name);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(source_name + ": YAML syntax error (line " + std::to_string(e.mark.line + 1) +
                      "): " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw ConfigError(source_name + ": empty configuration");
  r.onlyKeys(root, "", {"version", "scenario", "contacts", "stand", "standup"});
  PlannerConfig c;
  c.source = source_name;
  r.number(r.required(root, "", "version"), "version", 1, 1, false);
  c.scenario = r.text(r.required(root, "", "scenario"), "scenario");
  if (c.scenario.empty()) r.fail("scenario", root["scenario"], "must not be empty");

  const YAML::Node contacts = r.required(root, "", "contacts");
  if (!contacts.IsSequence()) r.fail("contacts", contacts, "expected a list of contact names");
  c.contacts = {};
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const std::string key = "contacts[" + std::to_string(i) + "]";
    const std::string name = r.text(contacts[i], key);
    std::size_t idx = kNumContacts;
    for (std::size_t k = 0; k < kNumContacts; ++k) {
      if (kContactNames[k] == name) idx = k;
    }
    if (idx == kNumContacts)
      r.fail(key, contacts[i], "unknown contact '" + name + "' (r_sole, l_sole, r_hand, l_hand)");
    if (c.contacts[idx]) r.fail(key, contacts[i], "contact '" + name + "' listed twice");
    c.contacts[idx] = true;
  }
  if (!c.contacts[0] || !c.contacts[1]) {
    r.fail("contacts", contacts,
           "both soles (r_sole, l_sole) must be in the contact set of a standing phase");
  }

  const YAML::Node stand = r.required(root, "", "stand");
  if (!stand.IsMap()) r.fail("stand", stand, "expected a mapping");
  const std::string mode = r.text(r.required(stand, "stand", "mode"), "stand.mode");
  if (mode == "transition") {
    c.stand_mode = StandMode::kTransition;
    r.onlyKeys(stand, "stand", {"mode", "target_xy", "target_height", "transition_time"});
    const YAML::Node xy = r.required(stand, "stand", "target_xy");
    if (!xy.IsSequence() || xy.size() != 2) r.fail("stand.target_xy", xy, "expected 2 numbers [x, y]");
    c.target_x = r.number(xy[0], "stand.target_xy[0]", -2.0, 2.0, false);
    c.target_y = r.number(xy[1], "stand.target_xy[1]", -2.0, 2.0, false);
    c.target_height =
        r.number(r.required(stand, "stand", "target_height"), "stand.target_height", 0.0, 2.0, false);
    c.transition_time =
        r.number(r.required(stand, "stand", "transition_time"), "stand.transition_time", 0.0, 60.0, true);
  } else if (mode == "hold") {
    c.stand_mode = StandMode::kHold;
    r.onlyKeys(stand, "stand", {"mode"});
  } else {
    r.fail("stand.mode", stand["mode"], "expected 'transition' or 'hold' (got '" + mode + "')");
  }
  if (root["standup"]) parseStandUp(r, root["standup"], c);
  return c;
}

PlannerConfig loadPlannerConfig(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ConfigError(path + ": cannot open the planner configuration file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parsePlannerConfig(ss.str(), path);
}

}  // namespace toro::planning
