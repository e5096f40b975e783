#include "toro/core/node_options.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace toro {

const char* toString(RunMode mode) noexcept {
  return mode == RunMode::kLockstep ? "lockstep" : "realtime";
}

std::optional<double> parseFiniteNumber(const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (...) {
    return std::nullopt;
  }
  if (used != text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

void addLockstepCommandDelay(Settings& settings, std::uint64_t& delay) {
  settings.choice("lockstep_command_delay", {"0", "1"},
                  [&delay](const std::string& v) { delay = v == "1" ? 1 : 0; });
}

Settings& Settings::number(const std::string& key, double lo, double hi, const std::string& unit,
                           std::function<void(double)> set) {
  entries_.push_back({key, [=, set = std::move(set)](const std::string& k, const std::string& v) {
                        const std::optional<double> x = parseFiniteNumber(v);
                        if (!x || *x < lo || *x > hi) {
                          std::ostringstream os;
                          os << "--set " << k << "=" << v << ": expected a number in [" << lo << ", " << hi
                             << "]" << (unit.empty() ? "" : " " + unit);
                          throw std::invalid_argument(os.str());
                        }
                        set(*x);
                      }});
  return *this;
}

Settings& Settings::choice(const std::string& key, std::vector<std::string> choices,
                           std::function<void(const std::string&)> set) {
  entries_.push_back(
      {key, [choices = std::move(choices), set = std::move(set)](const std::string& k, const std::string& v) {
         if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
           std::string list;
           for (const auto& c : choices) list += (list.empty() ? "'" : ", '") + c + "'";
           throw std::invalid_argument("--set " + k + "=" + v + ": expected one of " + list);
         }
         set(v);
       }});
  return *this;
}

Settings& Settings::text(const std::string& key, std::function<void(const std::string&)> set) {
  entries_.push_back({key, [set = std::move(set)](const std::string& k, const std::string& v) {
                        if (v.empty()) throw std::invalid_argument("--set " + k + "=: expected a value");
                        set(v);
                      }});
  return *this;
}

void Settings::apply(const std::vector<std::string>& extra) const {
  for (const std::string& kv : extra) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    const auto it =
        std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.key == key; });
    if (it == entries_.end()) {
      std::string known;
      for (const Entry& e : entries_) known += (known.empty() ? "" : ", ") + e.key;
      throw std::invalid_argument("--set " + key + ": unknown " + process_ +
                                  " setting (known: " + (known.empty() ? "none" : known) + ")");
    }
    it->apply(key, value);
  }
}

std::string scenarioName(const std::string& scenario_option) {
  const std::filesystem::path p(scenario_option);
  const bool is_file = scenario_option.find('/') != std::string::npos ||
                       (scenario_option.size() > 5 && p.extension() == ".yaml");
  const std::string name = is_file ? p.stem().string() : scenario_option;
  if (name.empty() ||
      name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") !=
          std::string::npos) {
    throw std::invalid_argument("--scenario '" + scenario_option +
                                "' is neither a scenario name nor a .yaml file");
  }
  return name;
}

std::string serviceConfigPath(const NodeOptions& options, const std::string& dir,
                              const std::string& fallback_file) {
  if (!options.config.empty()) return options.config;
  const std::string own = dir + "/" + scenarioName(options.scenario) + ".yaml";
  if (fallback_file.empty() || std::filesystem::exists(own)) return own;
  return dir + "/" + fallback_file;
}

double settingNumber(const std::string& key, const std::string& value, double lo, double hi) {
  const std::optional<double> v = parseFiniteNumber(value);
  if (!v || !(*v >= lo && *v <= hi)) {
    throw std::invalid_argument("--set " + key + "=" + value + ": expected a number in [" +
                                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return *v;
}

int domainFromEnvironment() {
  const char* env = std::getenv("TORO_DOMAIN_ID");
  if (env == nullptr || *env == '\0') return 0;
  char* end = nullptr;
  const long v = std::strtol(env, &end, 10);
  if (*end != '\0' || v < 0 || v > 232) {
    throw std::invalid_argument(std::string("TORO_DOMAIN_ID='") + env +
                                "' is not a DDS domain id (an integer in 0..232)");
  }
  return static_cast<int>(v);
}

std::optional<NodeOptions> parseNodeOptions(const std::string& process_name, int argc, char** argv,
                                            bool is_bridge) {
  NodeOptions o;
  o.process_name = process_name;
  CLI::App app{process_name + ": a toro-standup process"};
  std::optional<int> domain;
  std::string mode = "lockstep";
  app.add_option("--domain", domain, "DDS domain id (default: $TORO_DOMAIN_ID or 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--mode", mode, "lockstep | realtime")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--run-dir", o.run_dir, "run folder (default: $TORO_RUN_DIR)");
  app.add_option("--scenario", o.scenario, "scenario name or file");
  app.add_option("--config", o.config, "process configuration file");
  app.add_option("--qos", o.qos_file, "Fast DDS XML profiles (default: $FASTRTPS_DEFAULT_PROFILES_FILE)");
  app.add_option("--set", o.extra, "process-specific key=value setting (repeatable)");
  if (is_bridge) app.add_option("--ticks", o.ticks, "stop after this many ticks (0: until signalled)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    std::cout << app.help();
    return std::nullopt;
  } catch (const CLI::ParseError& e) {
    throw std::invalid_argument(process_name + ": bad command line: " + e.what());
  }
  o.mode = mode == "realtime" ? RunMode::kRealtime : RunMode::kLockstep;
  o.domain = domain ? *domain : domainFromEnvironment();
  if (o.run_dir.empty()) {
    if (const char* env = std::getenv("TORO_RUN_DIR")) o.run_dir = env;
  }
  for (const auto& kv : o.extra) {
    if (kv.find('=') == std::string::npos || kv.front() == '=') {
      throw std::invalid_argument(process_name + ": --set '" + kv + "' is not key=value");
    }
  }
  return o;
}

}  // namespace toro
