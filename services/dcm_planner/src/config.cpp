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
  r.onlyKeys(root, "", {"version", "scenario", "contacts", "stand"});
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
