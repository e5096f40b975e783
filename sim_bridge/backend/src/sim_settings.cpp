// sim_bridge's --set settings and its plant. Start-up only: allocates, throws std::invalid_argument
// naming the flag and the problem (exit code 2).
#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "toro/sim/bullet_world_plant.hpp"
#include "toro/sim/placeholder_plant.hpp"
#include "toro/sim/sim_backend.hpp"

namespace toro::sim {
namespace {

using Override = WorldOverrides;

std::vector<std::string> splitOn(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == sep) {
      parts.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  return parts;
}

// --set push=T:FX,FY,FZ:DUR[:BODY][;T:...]  (start [s] of simulation time, world force [N], duration [s],
// frame, default pelvis), or push=none.
ScheduledPush parsePush(const std::string& value) {
  const std::string what = "--set push=" + value + ": ";
  const std::vector<std::string> parts = splitOn(value, ':');
  if (parts.size() != 3 && parts.size() != 4) {
    throw std::invalid_argument(what + "expected START_S:FX,FY,FZ:DURATION_S[:BODY]");
  }
  auto number = [&](const std::string& text, const char* name) {
    const std::optional<double> v = parseFiniteNumber(text);
    if (!v) throw std::invalid_argument(what + name + " '" + text + "' is not a finite number");
    return *v;
  };
  ScheduledPush p;
  p.start_s = number(parts[0], "start");
  double f[3];
  std::size_t b = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t e = k < 2 ? parts[1].find(',', b) : parts[1].size();
    if (e == std::string::npos) throw std::invalid_argument(what + "force needs three components FX,FY,FZ");
    f[k] = number(parts[1].substr(b, e - b), "force component");
    b = e + 1;
  }
  if (b <= parts[1].size())
    throw std::invalid_argument(what + "force needs exactly three components FX,FY,FZ");
  p.force = Vec3{f[0], f[1], f[2]};
  p.duration_s = number(parts[2], "duration");
  if (p.start_s < 0 || p.duration_s <= 0 || p.duration_s > 60) {
    throw std::invalid_argument(what + "start must be >= 0 s and duration in (0, 60] s");
  }
  if (parts.size() == 4) p.body = parts[3];
  return p;
}

// ---- campaign knobs on the simulated world (--set start_com_dx= mass_scale= com_offset= friction=
// sensor_noise=) ----

bool isWorldOverrideKey(const std::string& key) {
  return key == "start_com_dx" || key == "mass_scale" || key == "com_offset" || key == "friction" ||
         key == "sensor_noise";
}

std::string formatNumber(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

// `value` as a finite number in [lo, hi]; the message names the key, the value and the range.
double worldNumber(const std::string& key, const std::string& value, double lo, double hi,
                   const std::string& what, const std::string& keyword = "") {
  const std::optional<double> v = parseFiniteNumber(value);
  if (!v || !(*v >= lo && *v <= hi)) {
    std::ostringstream os;
    os << "--set " << key << "=" << value << ": expected ";
    if (!keyword.empty()) os << "'" << keyword << "' or ";
    os << what << " in [" << lo << ", " << hi << "]";
    throw std::invalid_argument(os.str());
  }
  return *v;
}

// --set com_offset=DX,DY,DZ, each in [-kComOffsetMax, kComOffsetMax] m.
Eigen::Vector3d parseComOffset(const std::string& value) {
  const std::vector<std::string> parts = splitOn(value, ',');
  std::ostringstream range_text;
  range_text << "[" << -Override::kComOffsetMax << ", " << Override::kComOffsetMax << "] m";
  const std::string range = range_text.str();
  if (parts.size() != 3)
    throw std::invalid_argument("--set com_offset=" + value + ": expected DX,DY,DZ (three numbers, each in " +
                                range + ")");
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const std::optional<double> v = parseFiniteNumber(parts[static_cast<std::size_t>(k)]);
    if (!v || !(std::abs(*v) <= Override::kComOffsetMax)) {
      throw std::invalid_argument("--set com_offset=" + value + ": component " + std::string(1, "xyz"[k]) +
                                  " '" + parts[static_cast<std::size_t>(k)] + "' is not a finite number in " +
                                  range);
    }
    offset(k) = *v;
  }
  return offset;
}

// Parses the world knobs among the --set settings; `given` receives the keys set to non-default values.
WorldOverrides worldOverridesFrom(const NodeOptions& o, std::vector<std::string>& given) {
  WorldOverrides w;
  for (const auto& kv : o.extra) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (key == "start_com_dx") {
      w.start_com_dx =
          worldNumber(key, value, -Override::kStartComDxMax, Override::kStartComDxMax, "a CoM x offset [m]");
    } else if (key == "mass_scale") {
      w.mass_scale =
          worldNumber(key, value, Override::kMassScaleMin, Override::kMassScaleMax, "a mass factor");
    } else if (key == "com_offset") {
      w.com_offset = parseComOffset(value);
    } else if (key == "friction") {
      if (value != "scenario")
        w.ground_friction = worldNumber(key, value, Override::kFrictionMin, Override::kFrictionMax,
                                        "a ground friction coefficient", "scenario");
    } else if (key == "sensor_noise") {
      if (value != "config")
        w.sensor_noise_scale = worldNumber(key, value, 0.0, Override::kSensorNoiseScaleMax,
                                           "a factor of the reference noise level", "config");
    }
  }
  // Keys whose value changes the world (for the placeholder plant's refusal).
  const WorldOverrides d;
  if (w.start_com_dx != d.start_com_dx) given.push_back("start_com_dx");
  if (w.mass_scale != d.mass_scale) given.push_back("mass_scale");
  if (w.com_offset != d.com_offset) given.push_back("com_offset");
  if (w.ground_friction) given.push_back("friction");
  if (w.sensor_noise_scale) given.push_back("sensor_noise");
  return w;
}

}  // namespace

SimSettings simSettingsFrom(const NodeOptions& o) {
  SimSettings s;
  s.core.lockstep = o.mode == RunMode::kLockstep;
  s.core.default_damping = 20.0;  // safe_damping [N m s/rad]
  for (const auto& kv : o.extra) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
    auto num = [&](double lo, double hi) { return settingNumber(key, value, lo, hi); };
    if (bridge::parseCoreSetting(key, value, s.core))
      continue;
    else if (key == "command_timeout_ms")
      s.core.command_timeout_ns = static_cast<std::int64_t>(num(1, 60000) * 1e6);
    else if (key == "resend_ms")
      s.core.resend_ns = static_cast<std::int64_t>(num(1, 10000) * 1e6);
    else if (key == "safe_damping")
      s.core.default_damping = num(0, 200);
    else if (isWorldOverrideKey(key))
      continue;  // the plant's (worldOverridesFrom)
    else if (key == "push") {
      // "none", or pushes separated by ';' (the deploy profile always passes the variable).
      if (value == "none") continue;
      for (const std::string& one : splitOn(value, ';')) s.pushes.push_back(parsePush(one));
    } else if (key == "plant") {
      if (value != "bullet" && value != "placeholder") {
        throw std::invalid_argument("--set plant=" + value + ": expected bullet or placeholder");
      }
    } else
      throw std::invalid_argument("--set " + key + ": unknown sim_bridge setting");
  }
  std::stable_sort(s.pushes.begin(), s.pushes.end(),
                   [](const ScheduledPush& a, const ScheduledPush& b) { return a.start_s < b.start_s; });
  return s;
}

std::unique_ptr<Plant> makePlant(const NodeOptions& o) {
  bool placeholder = false;
  for (const auto& kv : o.extra) placeholder |= kv == "plant=placeholder";
  std::vector<std::string> given;
  const WorldOverrides overrides = worldOverridesFrom(o, given);
  if (placeholder) {
    if (!given.empty())
      throw std::invalid_argument("--set " + given.front() +
                                  ": only with the Bullet plant (plant=placeholder has no simulated world)");
    return std::make_unique<PlaceholderJointPlant>(PlaceholderJointPlant::Config{});
  }
  try {
    const auto scenario = loadScenario(resolveScenarioPath(o.scenario));
    const auto physics = loadPhysicsConfig(o.config.empty() ? defaultPhysicsConfigPath() : o.config);
    if (overrides.ground_friction && !scenario.scene.ground.enabled) {
      throw std::invalid_argument("--set friction=" + formatNumber(*overrides.ground_friction) +
                                  ": the scenario '" + scenario.name + "' (" + scenario.source +
                                  ") has no ground");
    }
    return makeBulletWorldPlant(scenario, physics, overrides);
  } catch (const WorldConfigError& e) {
    throw std::invalid_argument(e.what());  // bad scenario/physics input: exit code 2
  }
}

}  // namespace toro::sim
