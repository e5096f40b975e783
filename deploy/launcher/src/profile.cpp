#include "toro_launch/profile.hpp"

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <regex>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace toro::launch {
namespace {

namespace fs = std::filesystem;

bool isIdentifier(const std::string& s) {
  static const std::regex kRe("[A-Za-z_][A-Za-z0-9_]*");
  return std::regex_match(s, kRe);
}

bool isBuiltin(const std::string& s) {
  return std::any_of(std::begin(kBuiltinVariables), std::end(kBuiltinVariables),
                     [&](const char* b) { return s == b; });
}

std::optional<long long> parseInt(const std::string& s) {
  long long v = 0;
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  if (begin != end && *begin == '+') ++begin;
  auto [ptr, ec] = std::from_chars(begin, end, v);
  if (ec != std::errc() || ptr != end || begin == end) return std::nullopt;
  return v;
}

std::string join(const std::vector<std::string>& items, const char* sep) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) {
    if (i) out += sep;
    out += items[i];
  }
  return out;
}

// A reference `${name}` or `${name:modifier}` found in a template.
struct Reference {
  std::string name;
  std::string modifier;
};

// Splits a template into literal text and references; throws on malformed references.
template <typename OnLiteral, typename OnReference>
void scanTemplate(const std::string& text, const std::string& context, OnLiteral on_literal,
                  OnReference on_reference) {
  size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c != '$') {
      on_literal(c);
      ++i;
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '$') {
      on_literal('$');
      i += 2;
      continue;
    }
    if (i + 1 >= text.size() || text[i + 1] != '{') {
      throw ProfileError(context + ": lone '$' in \"" + text +
                         "\" (write $$ for a literal '$', ${name} for a variable)");
    }
    const size_t close = text.find('}', i + 2);
    if (close == std::string::npos) {
      throw ProfileError(context + ": unterminated '${' in \"" + text + "\"");
    }
    const std::string body = text.substr(i + 2, close - i - 2);
    Reference ref;
    const size_t colon = body.find(':');
    ref.name = body.substr(0, colon);
    if (colon != std::string::npos) ref.modifier = body.substr(colon + 1);
    if (!isIdentifier(ref.name)) {
      throw ProfileError(context + ": bad variable reference '${" + body + "}' in \"" + text + "\"");
    }
    if (colon != std::string::npos && ref.modifier != "slug") {
      throw ProfileError(context + ": unknown modifier ':" + ref.modifier + "' in '${" + body +
                         "}' (the only modifier is ':slug')");
    }
    on_reference(ref);
    i = close + 1;
  }
}

class Loader {
 public:
  explicit Loader(fs::path file) : file_(std::move(file)) {}

  Profile load() {
    YAML::Node root;
    try {
      root = YAML::LoadFile(file_.string());
    } catch (const YAML::BadFile&) {
      throw ProfileError(file_.string() + ": cannot read profile file");
    } catch (const YAML::ParserException& e) {
      throw ProfileError(file_.string() + ":" + std::to_string(e.mark.line + 1) + ":" +
                         std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
    }
    try {
      return loadRoot(root);
    } catch (const YAML::Exception& e) {
      // Anything yaml-cpp throws beyond syntax errors (should not happen with the checks below).
      throw ProfileError(file_.string() + ": " + e.what());
    }
  }

 private:
  [[noreturn]] void fail(const YAML::Node& node, const std::string& path, const std::string& problem) const {
    throw ProfileError(where(node) + ": " + path + ": " + problem);
  }

  std::string where(const YAML::Node& node) const {
    std::string w = file_.string();
    if (node.IsDefined()) {
      const YAML::Mark m = node.Mark();
      if (m.line >= 0) w += ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
    }
    return w;
  }

  void checkKeys(const YAML::Node& map, const std::string& path,
                 const std::vector<std::string>& allowed) const {
    if (!map.IsMap()) fail(map, path, "expected a mapping");
    std::set<std::string> seen;
    for (const auto& kv : map) {
      const std::string key = kv.first.as<std::string>();
      const std::string key_path = path.empty() ? key : path + "." + key;
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        fail(kv.first, key_path, "unknown key '" + key + "' (allowed: " + join(allowed, ", ") + ")");
      }
      if (!seen.insert(key).second) fail(kv.first, key_path, "key given twice");
    }
  }

  std::string scalar(const YAML::Node& node, const std::string& path) const {
    if (!node.IsScalar()) fail(node, path, "expected a single value (string or number)");
    return node.Scalar();
  }

  int integer(const YAML::Node& node, const std::string& path, long long lo, long long hi) const {
    const std::string s = scalar(node, path);
    const auto v = parseInt(s);
    if (!v) fail(node, path, "'" + s + "' is not an integer");
    if (*v < lo || *v > hi) {
      fail(node, path,
           std::to_string(*v) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return static_cast<int>(*v);
  }

  void checkTemplate(const YAML::Node& node, const std::string& path, const std::string& text,
                     bool allow_run_dir = true) const {
    scanTemplate(
        text, where(node) + ": " + path, [](char) {},
        [&](const Reference& ref) {
          if (ref.name == "run_dir" && !allow_run_dir) fail(node, path, "run_dir cannot refer to ${run_dir}");
          if (isBuiltin(ref.name) || declared_.count(ref.name)) return;
          std::vector<std::string> known(declared_.begin(), declared_.end());
          for (const char* b : kBuiltinVariables) known.emplace_back(b);
          fail(node, path,
               "reference to undeclared variable '${" + ref.name + "}' (known: " + join(known, ", ") + ")");
        });
  }

  void loadVariables(const YAML::Node& vars, Profile& p) {
    if (!vars.IsMap())
      fail(vars, "variables", "expected a mapping of variable name to default or to {default: ...}");
    for (const auto& kv : vars) {
      VariableSpec v;
      v.name = kv.first.as<std::string>();
      const std::string path = "variables." + v.name;
      v.where = where(kv.first);
      if (!isIdentifier(v.name))
        fail(kv.first, path, "variable names are identifiers ([A-Za-z_][A-Za-z0-9_]*)");
      if (isBuiltin(v.name))
        fail(kv.first, path, "'" + v.name + "' is a built-in variable and cannot be declared");
      if (declared_.count(v.name)) fail(kv.first, path, "variable declared twice");
      const YAML::Node& body = kv.second;
      if (body.IsScalar()) {
        v.default_value = body.Scalar();
      } else if (body.IsMap()) {
        checkKeys(body, path, {"default", "choices", "type", "min", "max", "env", "description"});
        if (!body["default"]) fail(body, path, "missing required key 'default'");
        v.default_value = scalar(body["default"], path + ".default");
        if (const auto t = body["type"]) {
          const std::string ts = scalar(t, path + ".type");
          if (ts == "int") {
            v.type = VariableType::kInt;
          } else if (ts != "string") {
            fail(t, path + ".type", "invalid value '" + ts + "' (expected string|int)");
          }
        }
        if (const auto c = body["choices"]) {
          if (!c.IsSequence() || c.size() == 0)
            fail(c, path + ".choices", "expected a non-empty list of values");
          for (size_t i = 0; i < c.size(); ++i)
            v.choices.push_back(scalar(c[i], path + ".choices[" + std::to_string(i) + "]"));
        }
        for (const char* bound : {"min", "max"}) {
          if (const auto b = body[bound]) {
            if (v.type != VariableType::kInt) fail(b, path + "." + bound, "only allowed with type: int");
            const std::string s = scalar(b, path + "." + bound);
            const auto n = parseInt(s);
            if (!n) fail(b, path + "." + bound, "'" + s + "' is not an integer");
            (std::string(bound) == "min" ? v.min : v.max) = *n;
          }
        }
        if (const auto e = body["env"]) {
          v.env = scalar(e, path + ".env");
          if (!isIdentifier(v.env))
            fail(e, path + ".env", "'" + v.env + "' is not an environment variable name");
        }
        if (const auto d = body["description"]) v.description = scalar(d, path + ".description");
      } else {
        fail(body, path, "expected a default value or a mapping {default: ..., choices: [...], ...}");
      }
      if (v.name == kRealtimeSchedulingVariable || v.name == kSecurityVariable) {
        const std::set<std::string> choices(v.choices.begin(), v.choices.end());
        if (v.type != VariableType::kString || choices != std::set<std::string>{"on", "off"} ||
            v.choices.size() != 2) {
          fail(kv.first, path,
               "'" + v.name + "' switches the processes' " +
                   (v.name == kSecurityVariable ? "DDS Security" : "scheduling entries") +
                   " and must be declared as {default: off, choices: [on, off]}");
        }
      }
      // The default must itself be acceptable, so a profile cannot ship a broken default.
      try {
        checkValue(v, v.default_value, "default");
      } catch (const ProfileError& e) {
        fail(body.IsMap() ? body["default"] : body, path + ".default", e.what());
      }
      declared_.insert(v.name);
      p.variables.push_back(std::move(v));
    }
  }

  Condition parseCondition(const YAML::Node& node, const std::string& path, const Profile& p) const {
    static const std::regex kRe(R"(\s*([A-Za-z_][A-Za-z0-9_]*)\s*(==|!=)\s*([^\s]+)\s*)");
    const std::string text = scalar(node, path);
    std::smatch m;
    if (!std::regex_match(text, m, kRe)) {
      fail(node, path,
           "cannot parse condition '" + text + "' (expected 'variable == value' or 'variable != value')");
    }
    Condition c{m[1].str(), m[2].str() == "==", m[3].str(), text};
    const VariableSpec* v = p.findVariable(c.variable);
    if (!v) fail(node, path, "condition '" + text + "' uses undeclared variable '" + c.variable + "'");
    if (!v->choices.empty() && std::find(v->choices.begin(), v->choices.end(), c.value) == v->choices.end()) {
      fail(node, path,
           "condition '" + text + "' compares with '" + c.value + "', which is not one of " + c.variable +
               "'s choices (" + join(v->choices, ", ") + ")");
    }
    return c;
  }

  // Keys shared by `defaults:` and each process.
  void loadProcessSettings(const YAML::Node& m, const std::string& path, ProcessSpec& s) const {
    if (const auto n = m["start_delay_ms"])
      s.start_delay_ms = integer(n, path + ".start_delay_ms", 0, 600000);
    if (const auto n = m["stop_timeout_ms"])
      s.stop_timeout_ms = integer(n, path + ".stop_timeout_ms", 1, 600000);
    if (const auto n = m["max_restarts"]) s.max_restarts = integer(n, path + ".max_restarts", 0, 1000);
    if (const auto n = m["restart_delay_ms"])
      s.restart_delay_ms = integer(n, path + ".restart_delay_ms", 0, 600000);
    if (const auto n = m["restart"]) {
      const std::string r = scalar(n, path + ".restart");
      if (r == "never") {
        s.restart = RestartPolicy::kNever;
      } else if (r == "on-failure") {
        s.restart = RestartPolicy::kOnFailure;
      } else {
        fail(n, path + ".restart", "invalid value '" + r + "' (expected never|on-failure)");
      }
    }
  }

  SchedulingSpec loadScheduling(const YAML::Node& m, const std::string& path) const {
    checkKeys(m, path, {"policy", "priority", "cpus", "mlockall"});
    if (m.size() == 0) fail(m, path, "expected at least one of policy, priority, cpus, mlockall");
    SchedulingSpec s;
    if (const auto n = m["policy"]) {
      const std::string policy = scalar(n, path + ".policy");
      if (policy == "fifo") {
        s.policy = SchedPolicy::kFifo;
      } else if (policy != "other") {
        fail(n, path + ".policy", "invalid value '" + policy + "' (expected fifo|other)");
      }
    }
    if (const auto n = m["priority"]) {
      if (s.policy != SchedPolicy::kFifo)
        fail(n, path + ".priority", "only allowed with policy: fifo (SCHED_OTHER has no static priority)");
      s.priority = integer(n, path + ".priority", 1, 99);
    } else if (s.policy == SchedPolicy::kFifo) {
      fail(m, path, "policy: fifo needs a priority (1..99)");
    }
    if (const auto n = m["cpus"]) {
      if (!n.IsSequence() || n.size() == 0)
        fail(n, path + ".cpus", "expected a non-empty list of CPU indices");
      for (size_t j = 0; j < n.size(); ++j) {
        const std::string cpu_path = path + ".cpus[" + std::to_string(j) + "]";
        const int cpu = integer(n[j], cpu_path, 0, CPU_SETSIZE - 1);
        if (std::find(s.cpus.begin(), s.cpus.end(), cpu) != s.cpus.end())
          fail(n[j], cpu_path, "CPU " + std::to_string(cpu) + " listed twice");
        s.cpus.push_back(cpu);
        s.cpu_where.push_back(where(n[j]) + ": " + cpu_path);
      }
    }
    if (const auto n = m["mlockall"]) {
      const std::string v = scalar(n, path + ".mlockall");
      if (v != "true" && v != "false")
        fail(n, path + ".mlockall", "invalid value '" + v + "' (expected true|false)");
      s.mlockall = v == "true";
    }
    return s;
  }

  void loadEnv(const YAML::Node& node, const std::string& path,
               std::vector<std::pair<std::string, std::string>>& out) const {
    if (!node.IsMap()) fail(node, path, "expected a mapping of environment variable to value");
    std::set<std::string> seen;
    for (const auto& kv : node) {
      const std::string name = kv.first.as<std::string>();
      const std::string key_path = path + "." + name;
      if (!isIdentifier(name)) fail(kv.first, key_path, "'" + name + "' is not an environment variable name");
      if (name == kDomainEnv || name == kQosEnv || name == kRunDirEnv) {
        fail(kv.first, key_path,
             name + " is set by the launcher (from the domain variable, qos_profiles_file and the run dir)");
      }
      if (name == kMlockallEnv) {
        fail(kv.first, key_path, name + " is set by the launcher (from scheduling.mlockall)");
      }
      if (name == kSecurityDirEnv) {
        fail(kv.first, key_path,
             name + " is set by the launcher (from the security and security_dir variables)");
      }
      if (!seen.insert(name).second) fail(kv.first, key_path, "key given twice");
      const std::string value = scalar(kv.second, key_path);
      checkTemplate(kv.second, key_path, value);
      out.emplace_back(name, value);
    }
  }

  Profile loadRoot(const YAML::Node& root) {
    Profile p;
    p.file = file_;
    if (!root.IsMap())
      fail(root, "(top level)", "a profile is a mapping with keys version, variables, processes, ...");
    checkKeys(root, "",
              {"version", "name", "description", "variables", "run_dir", "qos_profiles_file", "env",
               "defaults", "processes"});
    if (!root["version"]) fail(root, "version", "missing required key 'version' (use version: 1)");
    if (integer(root["version"], "version", 1, 1) != 1)
      fail(root["version"], "version", "only version 1 exists");
    if (const auto n = root["name"]) p.name = scalar(n, "name");
    if (const auto n = root["description"]) p.description = scalar(n, "description");
    if (const auto n = root["variables"]) loadVariables(n, p);

    p.run_dir = "runs/${utc_timestamp}";
    if (const auto n = root["run_dir"]) {
      p.run_dir = scalar(n, "run_dir");
      if (p.run_dir.empty()) fail(n, "run_dir", "must not be empty");
      checkTemplate(n, "run_dir", p.run_dir, false);
    }
    p.qos_profiles_file = "../qos/toro_qos.xml";
    if (const auto n = root["qos_profiles_file"]) {
      p.qos_profiles_file = scalar(n, "qos_profiles_file");
      if (p.qos_profiles_file.empty()) fail(n, "qos_profiles_file", "must not be empty");
      checkTemplate(n, "qos_profiles_file", p.qos_profiles_file);
    }
    if (const auto n = root["env"]) loadEnv(n, "env", p.env);

    ProcessSpec defaults;
    if (const auto d = root["defaults"]) {
      checkKeys(d, "defaults",
                {"start_delay_ms", "stop_timeout_ms", "restart", "max_restarts", "restart_delay_ms"});
      loadProcessSettings(d, "defaults", defaults);
    }

    const YAML::Node procs = root["processes"];
    if (!procs) fail(root, "processes", "missing required key 'processes'");
    if (!procs.IsSequence() || procs.size() == 0)
      fail(procs, "processes", "expected a non-empty list of processes");
    for (size_t i = 0; i < procs.size(); ++i) {
      const YAML::Node m = procs[i];
      std::string path = "processes[" + std::to_string(i) + "]";
      checkKeys(m, path,
                {"name", "exe", "args", "env", "when", "role", "start_delay_ms", "stop_timeout_ms", "restart",
                 "max_restarts", "restart_delay_ms", "scheduling", "description"});
      ProcessSpec s = defaults;
      if (!m["name"]) fail(m, path, "missing required key 'name'");
      s.name = scalar(m["name"], path + ".name");
      static const std::regex kNameRe("[A-Za-z0-9_][A-Za-z0-9_.-]*");
      if (!std::regex_match(s.name, kNameRe)) {
        fail(m["name"], path + ".name",
             "'" + s.name + "' is not a valid process name ([A-Za-z0-9_.-], used for file names)");
      }
      if (s.name == "toro_launch")
        fail(m["name"], path + ".name", "'toro_launch' is reserved for the launcher's own log");
      if (p.findProcess(s.name)) fail(m["name"], path + ".name", "process name '" + s.name + "' used twice");
      path += " (" + s.name + ")";
      s.where = where(m) + ": " + path;
      if (!m["exe"]) fail(m, path, "missing required key 'exe'");
      s.exe = scalar(m["exe"], path + ".exe");
      if (s.exe.empty()) fail(m["exe"], path + ".exe", "must not be empty");
      checkTemplate(m["exe"], path + ".exe", s.exe);
      if (const auto a = m["args"]) {
        if (!a.IsSequence()) fail(a, path + ".args", "expected a list of arguments");
        for (size_t j = 0; j < a.size(); ++j) {
          const std::string arg_path = path + ".args[" + std::to_string(j) + "]";
          s.args.push_back(scalar(a[j], arg_path));
          checkTemplate(a[j], arg_path, s.args.back());
        }
      }
      if (const auto e = m["env"]) loadEnv(e, path + ".env", s.env);
      if (const auto w = m["when"]) {
        if (w.IsSequence()) {
          for (size_t j = 0; j < w.size(); ++j)
            s.when.push_back(parseCondition(w[j], path + ".when[" + std::to_string(j) + "]", p));
        } else {
          s.when.push_back(parseCondition(w, path + ".when", p));
        }
      }
      if (const auto r = m["role"]) {
        const std::string role = scalar(r, path + ".role");
        if (role == "main") {
          s.role = Role::kMain;
        } else if (role != "service") {
          fail(r, path + ".role", "invalid value '" + role + "' (expected main|service)");
        }
      }
      loadProcessSettings(m, path, s);
      if (const auto n = m["scheduling"]) {
        s.scheduling = loadScheduling(n, path + ".scheduling");
        if (!p.findVariable(kRealtimeSchedulingVariable)) {
          fail(n, path + ".scheduling",
               std::string("scheduling entries are switched on by the variable '") +
                   kRealtimeSchedulingVariable +
                   "': declare it in variables: as {default: off, choices: [on, off]}");
        }
      }
      if (const auto d = m["description"]) s.description = scalar(d, path + ".description");
      p.processes.push_back(std::move(s));
    }
    return p;
  }

 public:
  // Throws a bare ProfileError("...problem...") when `value` does not fit `v`; callers add context.
  static void checkValue(const VariableSpec& v, const std::string& value, const std::string& what) {
    if (v.type == VariableType::kInt) {
      const auto n = parseInt(value);
      if (!n) throw ProfileError(what + " '" + value + "' of variable '" + v.name + "' is not an integer");
      if ((v.min && *n < *v.min) || (v.max && *n > *v.max)) {
        throw ProfileError(what + " " + value + " of variable '" + v.name + "' is out of range [" +
                           (v.min ? std::to_string(*v.min) : "-inf") + ", " +
                           (v.max ? std::to_string(*v.max) : "inf") + "]");
      }
    }
    if (!v.choices.empty() && std::find(v.choices.begin(), v.choices.end(), value) == v.choices.end()) {
      throw ProfileError(what + " '" + value + "' of variable '" + v.name +
                         "' is not one of: " + join(v.choices, ", "));
    }
  }

 private:
  fs::path file_;
  std::set<std::string> declared_;
};

bool conditionHolds(const Condition& c, const std::map<std::string, std::string>& values) {
  const auto it = values.find(c.variable);
  const bool eq = it != values.end() && it->second == c.value;
  return c.equal ? eq : !eq;
}

}  // namespace

const char* schedPolicyName(SchedPolicy policy) {
  return policy == SchedPolicy::kFifo ? "fifo" : "other";
}

const VariableSpec* Profile::findVariable(const std::string& n) const {
  for (const auto& v : variables)
    if (v.name == n) return &v;
  return nullptr;
}

const ProcessSpec* Profile::findProcess(const std::string& n) const {
  for (const auto& s : processes)
    if (s.name == n) return &s;
  return nullptr;
}

Profile loadProfile(const std::filesystem::path& file) {
  std::error_code ec;
  fs::path abs = fs::absolute(file, ec);
  if (ec) abs = file;
  return Loader(abs.lexically_normal()).load();
}

std::string slug(const std::string& value) {
  std::string base = fs::path(value).filename().string();
  if (base.empty()) base = value;
  const std::string stem = fs::path(base).stem().string();
  if (!stem.empty()) base = stem;
  for (char& c : base) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '-' || c == '_';
    if (!ok) c = '_';
  }
  return base.empty() ? "_" : base;
}

std::string substitute(const std::string& text, const std::map<std::string, std::string>& values,
                       const std::string& context) {
  std::string out;
  scanTemplate(
      text, context, [&](char c) { out += c; },
      [&](const Reference& ref) {
        const auto it = values.find(ref.name);
        if (it == values.end()) throw ProfileError(context + ": unknown variable '${" + ref.name + "}'");
        out += ref.modifier == "slug" ? slug(it->second) : it->second;
      });
  return out;
}

namespace {

using Values = std::map<std::string, std::string>;

bool forcedRestart(const LaunchOptions& options, const std::string& name) {
  return std::find(options.force_restart.begin(), options.force_restart.end(), name) !=
         options.force_restart.end();
}

// The command line's assignments (key -> (value, flag)), each naming a declared variable, none given
// twice with different values.
std::map<std::string, std::pair<std::string, std::string>> givenAssignments(const Profile& profile,
                                                                            const LaunchOptions& options,
                                                                            const std::string& pf) {
  std::map<std::string, std::pair<std::string, std::string>> given;
  for (const auto& a : options.assignments) {
    if (!profile.findVariable(a.key)) {
      std::vector<std::string> names;
      for (const auto& v : profile.variables) names.push_back(v.name);
      throw ProfileError(a.flag + ": profile " + pf + " declares no variable '" + a.key +
                         "' (declared: " + (names.empty() ? "none" : join(names, ", ")) + ")");
    }
    const auto it = given.find(a.key);
    if (it != given.end() && it->second.first != a.value) {
      throw ProfileError(a.flag + ": conflicts with " + it->second.second + " (variable '" + a.key +
                         "' given twice)");
    }
    given[a.key] = {a.value, a.flag};
  }
  return given;
}

// Command line > environment > default, each checked against the variable's type and choices; also
// listed in r.variables.
Values resolveVariables(const Profile& profile, const LaunchOptions& options,
                        const std::map<std::string, std::string>& environment, ResolvedLaunch& r) {
  const auto given = givenAssignments(profile, options, profile.file.string());
  Values values;
  for (const auto& v : profile.variables) {
    std::string value = v.default_value;
    if (const auto g = given.find(v.name); g != given.end()) {
      value = g->second.first;
      try {
        Loader::checkValue(v, value, "value");
      } catch (const ProfileError& e) {
        throw ProfileError(g->second.second + ": " + e.what());
      }
    } else if (!v.env.empty()) {
      if (const auto e = environment.find(v.env); e != environment.end() && !e->second.empty()) {
        value = e->second;
        try {
          Loader::checkValue(v, value, "value");
        } catch (const ProfileError& err) {
          throw ProfileError("environment variable " + v.env + ": " + err.what());
        }
      }
    }
    values[v.name] = value;
    r.variables.emplace_back(v.name, value);
  }
  return values;
}

// The run folder, the QoS profiles file and the environment every process gets.
void resolveRunEnvironment(const Profile& profile, const LaunchOptions& options, Values& values,
                           ResolvedLaunch& r) {
  const std::string pf = profile.file.string();
  if (options.run_dir) {
    r.run_dir = fs::absolute(*options.run_dir).lexically_normal();
    r.run_dir_is_default = false;
  } else {
    r.run_dir = fs::absolute(substitute(profile.run_dir, values, pf + ": run_dir")).lexically_normal();
  }
  values["run_dir"] = r.run_dir.string();

  fs::path qos = substitute(profile.qos_profiles_file, values, pf + ": qos_profiles_file");
  if (qos.is_relative()) qos = profile.file.parent_path() / qos;
  r.qos_profiles_file = qos.lexically_normal();
  if (!fs::exists(r.qos_profiles_file)) {
    r.warnings.push_back("QoS profiles file " + r.qos_profiles_file.string() + " does not exist (" + kQosEnv +
                         " is set to it anyway)");
  }

  r.env.emplace_back(kDomainEnv, values["domain"]);
  r.env.emplace_back(kQosEnv, r.qos_profiles_file.string());
  r.env.emplace_back(kRunDirEnv, r.run_dir.string());
  for (const auto& [k, t] : profile.env) r.env.emplace_back(k, substitute(t, values, pf + ": env." + k));
}

// security=on: the credentials folder and the optional set-up script.
void resolveSecurity(const Profile& profile, const Values& values, ResolvedLaunch& r) {
  const auto sec = values.find(kSecurityVariable);
  if (sec == values.end() || sec->second != "on") return;
  const auto dir = values.find(kSecurityDirVariable);
  if (dir == values.end() || dir->second.empty()) {
    throw ProfileError(profile.file.string() + ": variables: security=on needs a variable '" +
                       std::string(kSecurityDirVariable) + "' naming the credentials folder");
  }
  r.security_dir = fs::absolute(dir->second).lexically_normal();
  if (const auto setup = values.find(kSecuritySetupVariable);
      setup != values.end() && !setup->second.empty()) {
    fs::path script = setup->second;
    if (script.is_relative()) script = profile.file.parent_path() / script;
    r.security_setup = script.lexically_normal();
  }
}

// The process of `s` with these variables (its `when` holds); the CPUs of its scheduling checked
// against the machine's when realtime scheduling is on.
ResolvedProcess resolveProcess(const ProcessSpec& s, const Profile& profile, const LaunchOptions& options,
                               const Values& values, const fs::path& security_dir, bool realtime_scheduling,
                               int cpu_count) {
  ResolvedProcess p;
  p.name = s.name;
  const fs::path exe = substitute(s.exe, values, s.where + ".exe");
  if (exe.is_absolute()) {
    p.exe = exe;
  } else if (exe.has_parent_path()) {
    p.exe = (profile.file.parent_path() / exe).lexically_normal();
  } else {
    p.exe = options.bin_dir / exe;
  }
  p.exe_found = fs::is_regular_file(p.exe) && ::access(p.exe.c_str(), X_OK) == 0;
  p.argv.push_back(p.exe.string());
  for (size_t j = 0; j < s.args.size(); ++j) {
    p.argv.push_back(substitute(s.args[j], values, s.where + ".args[" + std::to_string(j) + "]"));
  }
  for (const auto& [k, t] : s.env) p.env.emplace_back(k, substitute(t, values, s.where + ".env." + k));
  if (!security_dir.empty()) p.env.emplace_back(kSecurityDirEnv, (security_dir / s.name).string());
  p.role = s.role;
  p.start_delay_ms = s.start_delay_ms;
  p.stop_timeout_ms = s.stop_timeout_ms;
  p.restart = s.restart;
  if (forcedRestart(options, s.name)) p.restart = RestartPolicy::kOnFailure;
  p.max_restarts = s.max_restarts;
  p.restart_delay_ms = s.restart_delay_ms;
  if (realtime_scheduling && s.scheduling) {
    const SchedulingSpec& sched = *s.scheduling;
    for (size_t j = 0; j < sched.cpus.size(); ++j) {
      if (sched.cpus[j] >= cpu_count) {
        throw ProfileError(sched.cpu_where[j] + ": process '" + s.name + "' asks for CPU " +
                           std::to_string(sched.cpus[j]) + ", which this machine does not have (it has " +
                           std::to_string(cpu_count) + " CPU" + (cpu_count == 1 ? "" : "s") + ": 0.." +
                           std::to_string(cpu_count - 1) + ")");
      }
    }
    p.scheduling = sched;
    if (sched.mlockall) p.env.emplace_back(kMlockallEnv, "1");
  }
  return p;
}

}  // namespace

ResolvedLaunch resolveLaunch(const Profile& profile, const LaunchOptions& options,
                             const std::map<std::string, std::string>& environment) {
  ResolvedLaunch r;
  r.profile_file = profile.file;
  r.bin_dir = options.bin_dir;
  const std::string pf = profile.file.string();

  Values values = resolveVariables(profile, options, environment, r);
  if (!profile.findVariable("domain")) {
    throw ProfileError(pf + ": variables: the profile must declare a 'domain' variable (it sets " +
                       std::string(kDomainEnv) + ")");
  }
  values["bin_dir"] = options.bin_dir.string();
  values["profile_dir"] = profile.file.parent_path().string();
  values["utc_timestamp"] = options.utc_timestamp;
  resolveRunEnvironment(profile, options, values, r);

  for (const auto& name : options.force_restart) {
    if (!profile.findProcess(name)) {
      std::vector<std::string> names;
      for (const auto& s : profile.processes) names.push_back(s.name);
      throw ProfileError("--restart " + name + ": profile " + pf + " has no process '" + name +
                         "' (processes: " + join(names, ", ") + ")");
    }
  }
  resolveSecurity(profile, values, r);

  const auto rt = values.find(kRealtimeSchedulingVariable);
  const bool realtime_scheduling = rt != values.end() && rt->second == "on";
  int cpu_count = options.cpu_count;
  if (cpu_count <= 0) cpu_count = static_cast<int>(std::max(1L, ::sysconf(_SC_NPROCESSORS_CONF)));

  std::string main_process;  // name of the active role: main process, if any
  for (const auto& s : profile.processes) {
    std::vector<std::string> failed;
    for (const auto& c : s.when)
      if (!conditionHolds(c, values)) failed.push_back(c.text);
    if (!failed.empty()) {
      r.skipped.push_back({s.name, "when: " + join(failed, ", ") + " is false"});
      if (forcedRestart(options, s.name))
        r.warnings.push_back("--restart " + s.name + ": process is not started with these variables");
      continue;
    }
    r.processes.push_back(
        resolveProcess(s, profile, options, values, r.security_dir, realtime_scheduling, cpu_count));
    if (r.processes.back().role == Role::kMain) {
      if (!main_process.empty()) {
        throw ProfileError(s.where + ".role: both '" + main_process + "' and '" + s.name +
                           "' are role: main with these variables (at most one process may be main)");
      }
      main_process = s.name;
    }
  }
  if (r.processes.empty()) throw ProfileError(pf + ": processes: no process is active with these variables");
  return r;
}

}  // namespace toro::launch
