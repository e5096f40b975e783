#pragma once
// Command-line options common to every toro process (the deploy launcher passes them).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace toro {

enum class RunMode { kLockstep, kRealtime };

const char* toString(RunMode mode) noexcept;

struct NodeOptions {
  std::string process_name;  // e.g. "state_estimator"
  int domain = 0;            // --domain, else $TORO_DOMAIN_ID, else 0
  RunMode mode = RunMode::kLockstep;
  std::string run_dir;             // --run-dir, else $TORO_RUN_DIR, else "" (no files written)
  std::string scenario = "stand";  // --scenario name or file
  std::string config;              // --config FILE (optional)
  std::uint64_t ticks = 0;         // bridges: stop after this many ticks (0 = until signalled)
  std::string qos_file;            // --qos FILE, else $FASTRTPS_DEFAULT_PROFILES_FILE, else the repo default
  std::vector<std::string> extra;  // process-specific "key=value" settings (--set)
};

/// Parses argv. Throws std::invalid_argument with a message naming the flag (or variable) and the problem;
/// `--help` prints usage and returns std::nullopt.
std::optional<NodeOptions> parseNodeOptions(const std::string& process_name, int argc, char** argv,
                                            bool is_bridge);

/// The whole of `text` as a finite number; nullopt for an empty text, trailing characters, NaN or Inf.
/// Start-up only (the --set settings of the nodes).
std::optional<double> parseFiniteNumber(const std::string& text);

/// The value of the setting `--set key=value` as a number in [lo, hi]. Throws std::invalid_argument
/// "--set key=value: expected a number in [lo, hi]" otherwise. Start-up only.
double settingNumber(const std::string& key, const std::string& value, double lo, double hi);

/// The `--set key=value` settings of one process, each key declared once with its check: the one way a
/// process reads them. Start-up only.
class Settings {
 public:
  explicit Settings(std::string process_name) : process_(std::move(process_name)) {}
  /// A number in [lo, hi] (unit in `unit`, for the messages, may be empty).
  Settings& number(const std::string& key, double lo, double hi, const std::string& unit,
                   std::function<void(double)> set);
  /// One of `choices`.
  Settings& choice(const std::string& key, std::vector<std::string> choices,
                   std::function<void(const std::string&)> set);
  /// Any non-empty text (a path, a list parsed by the caller, ...).
  Settings& text(const std::string& key, std::function<void(const std::string&)> set);
  /// Applies every `key=value` of `extra` in order. Throws std::invalid_argument "--set key=value: <problem>"
  /// for a bad value, "--set key: unknown <process> setting (known: ...)" for an unknown key.
  void apply(const std::vector<std::string>& extra) const;

 private:
  struct Entry {
    std::string key;
    std::function<void(const std::string& key, const std::string& value)> apply;
  };
  std::string process_;
  std::vector<Entry> entries_;
};

/// The key `lockstep_command_delay` (0|1) on `settings`, into `delay`: lockstep's ticks from a state to the
/// plant step its command drives (1: the step after RobotState(k) applies JointCommand(k-1), as realtime
/// and the robot do; 0: the tick's own, the plant waiting for the chain). One key of two processes: the
/// bridges step with it and the state estimator's eq. (23) takes the force of that command (the profile
/// passes the same value to both). Start-up only.
void addLockstepCommandDelay(Settings& settings, std::uint64_t& delay);
/// lockstep_command_delay when not given (the profile's default too).
inline constexpr std::uint64_t kDefaultLockstepCommandDelay = 1;

/// Ticks from a state to the step its command drives in `mode`: the lockstep setting, 1 in realtime (the
/// bridges apply a cycle's answer from the next cycle, as on the robot). Real-time safe.
constexpr std::uint64_t commandDelayTicks(RunMode mode, std::uint64_t lockstep_delay) noexcept {
  return mode == RunMode::kRealtime ? 1 : lockstep_delay;
}

/// The scenario's name, the one way every process reads `--scenario`: a name ([A-Za-z0-9_-]+) or a
/// scenario file (a path or a name ending in .yaml), whose file stem is the name. Throws
/// std::invalid_argument "--scenario 'VALUE' is neither a scenario name nor a .yaml file". Start-up only.
std::string scenarioName(const std::string& scenario_option);

/// A service's configuration file: `--config FILE` if given; else `<dir>/<scenario name>.yaml`, which must
/// exist when `fallback_file` is named (else `<dir>/<fallback_file>` is used) and otherwise is returned as
/// it is (the reader then names the missing file). Throws like scenarioName(). Start-up only.
std::string serviceConfigPath(const NodeOptions& options, const std::string& dir,
                              const std::string& fallback_file = "");

/// TORO_DOMAIN_ID parsed and range-checked (0..232, the RTPS port mapping limit). Throws on a bad value.
int domainFromEnvironment();

}  // namespace toro
