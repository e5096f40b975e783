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

std::string formatNumber(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

// `value` as a finite number in [lo, hi] (or as `keyword`, then nullopt); the message names the key, the
// value and what the number is, in the campaign knobs' words.
std::optional<double> worldNumber(const std::string& key, const std::string& value, double lo, double hi,
                                  const std::string& what, const std::string& keyword = "") {
  if (!keyword.empty() && value == keyword) return std::nullopt;
  const std::optional<double> v = parseFiniteNumber(value);
  if (!v || !(*v >= lo && *v <= hi)) {
    std::ostringstream os;
    os << "--set " << key << "=" << value << ": expected ";
    if (!keyword.empty()) os << "'" << keyword << "' or ";
    os << what << " in [" << lo << ", " << hi << "]";
    throw std::invalid_argument(os.str());
  }
  return v;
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

// Everything sim_bridge's --set may say, read once: the bridge's settings into `s`, the world's knobs into
// `w`, plant=placeholder into `placeholder` (the plant and the settings are built apart, from one reader).
struct SimSetup {
  SimSettings settings;
  WorldOverrides world;
  bool placeholder = false;
};

SimSetup readSimSetup(const NodeOptions& o) {
  SimSetup r;
  SimSettings& s = r.settings;
  WorldOverrides& w = r.world;
  s.core.lockstep = o.mode == RunMode::kLockstep;
  s.core.default_damping = 20.0;  // safe_damping [N m s/rad]
  Settings settings("sim_bridge");
  bridge::addCoreSettings(settings, s.core);
  settings
      .number("command_timeout_ms", 1, 60000, "ms",
              [&s](double v) { s.core.command_timeout_ns = static_cast<std::int64_t>(v * 1e6); })
      .number("resend_ms", 1, 10000, "ms",
              [&s](double v) { s.core.resend_ns = static_cast<std::int64_t>(v * 1e6); })
      .number("safe_damping", 0, 200, "N m s/rad", [&s](double v) { s.core.default_damping = v; })
      .text("push",
            [&s](const std::string& v) {
              // "none", or pushes separated by ';' (the deploy profile always passes the variable).
              if (v == "none") return;
              for (const std::string& one : splitOn(v, ';')) s.pushes.push_back(parsePush(one));
            })
      .choice("plant", {"bullet", "placeholder"},
              [&r](const std::string& v) { r.placeholder = v == "placeholder"; })
      .text("start_com_dx",
            [&w](const std::string& v) {
              w.start_com_dx = *worldNumber("start_com_dx", v, -Override::kStartComDxMax,
                                            Override::kStartComDxMax, "a CoM x offset [m]");
            })
      .text("mass_scale",
            [&w](const std::string& v) {
              w.mass_scale = *worldNumber("mass_scale", v, Override::kMassScaleMin, Override::kMassScaleMax,
                                          "a mass factor");
            })
      .text("com_offset", [&w](const std::string& v) { w.com_offset = parseComOffset(v); })
      .text("friction",
            [&w](const std::string& v) {
              w.ground_friction = worldNumber("friction", v, Override::kFrictionMin, Override::kFrictionMax,
                                              "a ground friction coefficient", "scenario");
            })
      .text("sensor_noise", [&w](const std::string& v) {
        w.sensor_noise_scale = worldNumber("sensor_noise", v, 0.0, Override::kSensorNoiseScaleMax,
                                           "a factor of the reference noise level", "config");
      });
  settings.apply(o.extra);
  std::stable_sort(s.pushes.begin(), s.pushes.end(),
                   [](const ScheduledPush& a, const ScheduledPush& b) { return a.start_s < b.start_s; });
  return r;
}

// The world knobs set to other than their defaults (for the placeholder plant's refusal).
std::vector<std::string> worldKnobsGiven(const WorldOverrides& w) {
  std::vector<std::string> given;
  const WorldOverrides d;
  if (w.start_com_dx != d.start_com_dx) given.push_back("start_com_dx");
  if (w.mass_scale != d.mass_scale) given.push_back("mass_scale");
  if (w.com_offset != d.com_offset) given.push_back("com_offset");
  if (w.ground_friction) given.push_back("friction");
  if (w.sensor_noise_scale) given.push_back("sensor_noise");
  return given;
}

}  // namespace

SimSettings simSettingsFrom(const NodeOptions& o) {
  return readSimSetup(o).settings;
}

std::unique_ptr<Plant> makePlant(const NodeOptions& o) {
  const SimSetup setup = readSimSetup(o);
  const WorldOverrides& overrides = setup.world;
  if (setup.placeholder) {
    const std::vector<std::string> given = worldKnobsGiven(overrides);
    if (!given.empty())
      throw std::invalid_argument("--set " + given.front() +
                                  ": only with the Bullet plant (plant=placeholder has no simulated world)");
    return std::make_unique<PlaceholderJointPlant>(PlaceholderJointPlant::Config{});
  }
  try {
    const auto scenario = loadScenario(resolveScenarioPath(o.scenario));
    const auto physics =
        core::loadConfig<PhysicsConfig>(o.config.empty() ? defaultPhysicsConfigPath() : o.config);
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
