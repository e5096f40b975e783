// Deploy profiles: the YAML description of which processes make up a toro-standup run, how they are
// started, stopped and restarted, and the variables (bridge, mode, scenario, ...) that select them.
// The schema is documented in deploy/profiles/README.md; loading is strict so that a typo in a
// profile fails before anything is started.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace toro::launch {

// A problem with a profile or with the values given for it. what() is the complete message, already
// naming the input (file:line:column and key path, or the command-line flag) and the problem.
class ProfileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class VariableType { kString, kInt };

struct VariableSpec {
  std::string name;
  std::string default_value;
  std::string env;  // environment variable that overrides the default when set; empty = none
  VariableType type = VariableType::kString;
  std::vector<std::string> choices;  // empty = any value of the type
  std::optional<long long> min;
  std::optional<long long> max;
  std::string description;
  std::string where;  // "file:line:col" of the declaration, for messages
};

// One `VAR == VALUE` / `VAR != VALUE` term of a `when:` condition; all terms must hold.
struct Condition {
  std::string variable;
  bool equal = true;
  std::string value;
  std::string text;  // as written, for messages
};

enum class RestartPolicy { kNever, kOnFailure };
enum class Role { kService, kMain };

enum class SchedPolicy { kOther, kFifo };

// A process's `scheduling:` entry (applied only with realtime_scheduling=on).
struct SchedulingSpec {
  SchedPolicy policy = SchedPolicy::kOther;
  int priority = 0;       // 1..99 with kFifo, 0 with kOther
  std::vector<int> cpus;  // CPU indices for the affinity mask; empty = not pinned
  bool mlockall = false;  // passed to the process as TORO_MLOCKALL=1 (mlockall does not survive exec)
  std::vector<std::string> cpu_where;  // "file:line:col: key.path" of each cpus entry, for messages
  // `cpus: "${variable}"`: a template giving the list at launch (comma-separated indices; empty: not
  // pinned), so that one profile places the processes on the machine's cores (empty = a literal list).
  std::string cpus_template;
  std::string cpus_template_where;
};

struct ProcessSpec {
  std::string name;
  std::string exe;                                       // template; a bare name is looked up in the bin dir
  std::vector<std::string> args;                         // templates
  std::vector<std::pair<std::string, std::string>> env;  // name -> template
  std::vector<Condition> when;
  Role role = Role::kService;
  int start_delay_ms = 0;
  int stop_timeout_ms = 3000;
  RestartPolicy restart = RestartPolicy::kNever;
  int max_restarts = 3;
  int restart_delay_ms = 1000;
  std::optional<SchedulingSpec> scheduling;
  std::string description;
  std::string where;  // "file:line:col: processes[i] (name)", for messages
};

struct Profile {
  std::filesystem::path file;  // absolute path of the profile
  std::string name;
  std::string description;
  std::vector<VariableSpec> variables;                   // in declaration order
  std::string run_dir;                                   // template, relative to the current directory
  std::string qos_profiles_file;                         // template, relative to the profile's directory
  std::vector<std::pair<std::string, std::string>> env;  // common to every process
  std::vector<ProcessSpec> processes;                    // in start order

  const VariableSpec* findVariable(const std::string& name) const;
  const ProcessSpec* findProcess(const std::string& name) const;
};

// Reads and validates a profile. Throws ProfileError on a missing file, YAML syntax errors, unknown
// keys, missing required keys, bad values and references to undeclared variables.
Profile loadProfile(const std::filesystem::path& file);

// Variables every template may use besides the declared ones (run_dir may use all but run_dir).
inline constexpr const char* kBuiltinVariables[] = {"run_dir", "bin_dir", "profile_dir", "utc_timestamp"};

// Environment variables the launcher sets itself; a profile may not set them.
inline constexpr const char* kDomainEnv = "TORO_DOMAIN_ID";
inline constexpr const char* kQosEnv = "FASTRTPS_DEFAULT_PROFILES_FILE";
inline constexpr const char* kRunDirEnv = "TORO_RUN_DIR";
// Set to "1" for a process whose scheduling entry asks for mlockall (common/node's runMain honours it).
inline constexpr const char* kMlockallEnv = "TORO_MLOCKALL";

// The profile variable (choices on|off) that switches every process's `scheduling:` entry on.
inline constexpr const char* kRealtimeSchedulingVariable = "realtime_scheduling";

// DDS Security (see deploy/security/README.md): with the variable `security` (choices on|off) on,
// the launcher runs `security_setup` (the credentials script, relative to the profile's folder; ""
// = none) with the folder `security_dir` (relative to the current directory) and gives each process
// TORO_DDS_SECURITY_DIR=<security_dir>/<process name>, which common/dds's Participant reads.
inline constexpr const char* kSecurityVariable = "security";
inline constexpr const char* kSecurityDirVariable = "security_dir";
inline constexpr const char* kSecuritySetupVariable = "security_setup";
inline constexpr const char* kSecurityDirEnv = "TORO_DDS_SECURITY_DIR";

// "fifo" / "other".
const char* schedPolicyName(SchedPolicy policy);

// What the command line adds to a profile.
struct LaunchOptions {
  // key=value assignments in command-line order; `flag` is how the user wrote it, for messages.
  struct Assignment {
    std::string key;
    std::string value;
    std::string flag;
  };
  std::vector<Assignment> assignments;
  std::optional<std::filesystem::path> run_dir;
  std::filesystem::path bin_dir;           // absolute
  std::vector<std::string> force_restart;  // processes whose policy becomes on-failure
  std::string utc_timestamp;               // e.g. 20261213T132125Z, used by ${utc_timestamp}
  int cpu_count = 0;                       // CPUs that scheduling.cpus may name; 0 = this machine's
};

struct ResolvedProcess {
  std::string name;
  std::filesystem::path exe;
  std::vector<std::string> argv;                         // argv[0] is the executable path
  std::vector<std::pair<std::string, std::string>> env;  // per-process overrides on top of the common
  Role role = Role::kService;
  int start_delay_ms = 0;
  int stop_timeout_ms = 0;
  RestartPolicy restart = RestartPolicy::kNever;
  int max_restarts = 0;
  int restart_delay_ms = 0;
  // Set only with realtime_scheduling=on and a `scheduling:` entry; otherwise the process inherits the
  // launcher's scheduling, as without the entry.
  std::optional<SchedulingSpec> scheduling;
  bool exe_found = false;
};

struct SkippedProcess {
  std::string name;
  std::string reason;  // the condition that failed
};

struct ResolvedLaunch {
  std::filesystem::path profile_file;
  std::vector<std::pair<std::string, std::string>> variables;  // declaration order
  std::filesystem::path run_dir;                               // absolute
  bool run_dir_is_default = true;
  std::filesystem::path bin_dir;
  std::filesystem::path qos_profiles_file;
  std::vector<std::pair<std::string, std::string>> env;  // common overrides, launcher's three first
  std::vector<ResolvedProcess> processes;                // active ones, in start order
  std::vector<SkippedProcess> skipped;
  std::vector<std::string> warnings;
  // With security=on: the credentials folder (absolute) and the script that makes it (absolute, empty =
  // none); empty security_dir = security off.
  std::filesystem::path security_dir;
  std::filesystem::path security_setup;
};

// Applies the command line to a profile: variable values (command line > environment > default),
// `when:` filtering, substitution, executable lookup. `getenv` is injectable for tests. Throws
// ProfileError for unknown variables, values outside a variable's type/choices, unknown --restart
// names, more than one active main process and (with realtime_scheduling=on) scheduling.cpus entries
// naming a CPU the machine does not have. Missing executables are reported through
// ResolvedProcess::exe_found, not thrown, so that --dry-run can still print the command lines.
ResolvedLaunch resolveLaunch(const Profile& profile, const LaunchOptions& options,
                             const std::map<std::string, std::string>& environment);

// Replaces ${name} and ${name:slug} (see README) in `text`; `$$` is a literal `$`. Throws
// ProfileError mentioning `context` for an unknown name or malformed reference.
std::string substitute(const std::string& text, const std::map<std::string, std::string>& values,
                       const std::string& context);

// The last path component without extension, with every character outside [A-Za-z0-9._-] replaced
// by '_': the scenario "configs/push recovery.yaml" becomes "push_recovery".
std::string slug(const std::string& value);

}  // namespace toro::launch
