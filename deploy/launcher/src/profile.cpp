#include "toro_launch/profile.hpp"

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <limits>
#include <regex>
#include <set>

#include "toro/core/params.hpp"

namespace toro::launch {
namespace {

namespace fs = std::filesystem;
using core::Param;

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

// Adds `cpu` (from `where`) to the affinity list of `s`; false when it is listed already.
bool addCpu(SchedulingSpec& s, int cpu, const std::string& where) {
  if (std::find(s.cpus.begin(), s.cpus.end(), cpu) != s.cpus.end()) return false;
  s.cpus.push_back(cpu);
  s.cpu_where.push_back(where);
  return true;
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

// Reads a profile through core::Param (MessageStyle::kProfile: "file:line:column: key.path: problem").
class Loader {
 public:
  explicit Loader(fs::path file) : file_(std::move(file)) {}

  Profile load() {
    try {
      return loadRoot(core::loadParams(file_.string(), "profile file", core::MessageStyle::kProfile));
    } catch (const core::ConfigError& e) {
      throw ProfileError(e.what());
    }
  }

 private:
  void checkTemplate(const Param& node, const std::string& text, bool allow_run_dir = true) const {
    scanTemplate(
        text, node.where(), [](char) {},
        [&](const Reference& ref) {
          if (ref.name == "run_dir" && !allow_run_dir) node.fail("run_dir cannot refer to ${run_dir}");
          if (isBuiltin(ref.name) || declared_.count(ref.name)) return;
          std::vector<std::string> known(declared_.begin(), declared_.end());
          for (const char* b : kBuiltinVariables) known.emplace_back(b);
          node.fail("reference to undeclared variable '${" + ref.name + "}' (known: " + join(known, ", ") +
                    ")");
        });
  }

  void loadVariables(const Param& vars, Profile& p) {
    if (!vars.isMap()) vars.fail("expected a mapping of variable name to default or to {default: ...}");
    for (const auto& [name, body] : vars.entries()) {
      VariableSpec v;
      v.name = name;
      const Param key = body.keyPlace();
      v.where = key.file() + ":" + std::to_string(key.line()) + ":" + std::to_string(key.column());
      if (!isIdentifier(v.name)) key.fail("variable names are identifiers ([A-Za-z_][A-Za-z0-9_]*)");
      if (isBuiltin(v.name)) key.fail("'" + v.name + "' is a built-in variable and cannot be declared");
      Param default_value = body;
      if (body.isMap()) {
        body.allowOnly({"default", "choices", "type", "min", "max", "env", "description"});
        default_value = body.at("default");
        v.default_value = default_value.text();
        if (const Param t = body.find("type"))
          v.type = t.choice<VariableType>({{"string", VariableType::kString}, {"int", VariableType::kInt}});
        if (const Param c = body.find("choices")) {
          if (!c.isList() || c.items().empty()) c.fail("expected a non-empty list of values");
          for (const Param& choice : c.items()) v.choices.push_back(choice.text());
        }
        for (const char* bound : {"min", "max"}) {
          if (const Param b = body.find(bound)) {
            if (v.type != VariableType::kInt) b.fail("only allowed with type: int");
            (std::string(bound) == "min" ? v.min : v.max) =
                b.integer(std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max());
          }
        }
        if (const Param e = body.find("env")) {
          v.env = e.text();
          if (!isIdentifier(v.env)) e.fail("'" + v.env + "' is not an environment variable name");
        }
        if (const Param d = body.find("description")) v.description = d.text();
      } else if (body.isNull() || body.isList()) {
        body.fail("expected a default value or a mapping {default: ..., choices: [...], ...}");
      } else {
        v.default_value = body.text();
      }
      if (v.name == kRealtimeSchedulingVariable || v.name == kSecurityVariable) {
        const std::set<std::string> choices(v.choices.begin(), v.choices.end());
        if (v.type != VariableType::kString || choices != std::set<std::string>{"on", "off"} ||
            v.choices.size() != 2) {
          key.fail("'" + v.name + "' switches the processes' " +
                   (v.name == kSecurityVariable ? "DDS Security" : "scheduling entries") +
                   " and must be declared as {default: off, choices: [on, off]}");
        }
      }
      // The default must itself be acceptable, so a profile cannot ship a broken default.
      try {
        checkValue(v, v.default_value, "default");
      } catch (const ProfileError& e) {
        default_value.fail(e.what());
      }
      declared_.insert(v.name);
      p.variables.push_back(std::move(v));
    }
  }

  Condition parseCondition(const Param& node, const Profile& p) const {
    static const std::regex kRe(R"(\s*([A-Za-z_][A-Za-z0-9_]*)\s*(==|!=)\s*([^\s]+)\s*)");
    const std::string text = node.text();
    std::smatch m;
    if (!std::regex_match(text, m, kRe)) {
      node.fail("cannot parse condition '" + text +
                "' (expected 'variable == value' or 'variable != value')");
    }
    Condition c{m[1].str(), m[2].str() == "==", m[3].str(), text};
    const VariableSpec* v = p.findVariable(c.variable);
    if (!v) node.fail("condition '" + text + "' uses undeclared variable '" + c.variable + "'");
    if (!v->choices.empty() && std::find(v->choices.begin(), v->choices.end(), c.value) == v->choices.end()) {
      node.fail("condition '" + text + "' compares with '" + c.value + "', which is not one of " +
                c.variable + "'s choices (" + join(v->choices, ", ") + ")");
    }
    return c;
  }

  // Keys shared by `defaults:` and each process.
  static void loadProcessSettings(const Param& m, ProcessSpec& s) {
    const auto setInt = [&](const char* key, int& value, int lo, int hi) {
      value = static_cast<int>(m.find(key).integerOr(value, lo, hi));
    };
    setInt("start_delay_ms", s.start_delay_ms, 0, 600000);
    setInt("stop_timeout_ms", s.stop_timeout_ms, 1, 600000);
    setInt("max_restarts", s.max_restarts, 0, 1000);
    setInt("restart_delay_ms", s.restart_delay_ms, 0, 600000);
    if (const Param n = m.find("restart"))
      s.restart = n.choice<RestartPolicy>(
          {{"never", RestartPolicy::kNever}, {"on-failure", RestartPolicy::kOnFailure}});
  }

  SchedulingSpec loadScheduling(const Param& m) const {
    m.allowOnly({"policy", "priority", "cpus", "mlockall"});
    if (m.entries().empty()) m.fail("expected at least one of policy, priority, cpus, mlockall");
    SchedulingSpec s;
    if (const Param n = m.find("policy"))
      s.policy = n.choice<SchedPolicy>({{"fifo", SchedPolicy::kFifo}, {"other", SchedPolicy::kOther}});
    if (const Param n = m.find("priority")) {
      if (s.policy != SchedPolicy::kFifo)
        n.fail("only allowed with policy: fifo (SCHED_OTHER has no static priority)");
      s.priority = static_cast<int>(n.integer(1, 99));
    } else if (s.policy == SchedPolicy::kFifo) {
      m.fail("policy: fifo needs a priority (1..99)");
    }
    if (const Param n = m.find("cpus"); n && !n.isList() && n.text().find("${") != std::string::npos) {
      s.cpus_template = n.text();
      checkTemplate(n, s.cpus_template);
      s.cpus_template_where = n.where();
    } else if (n) {
      if (!n.isList() || n.items().empty())
        n.fail("expected a non-empty list of CPU indices, or a template such as \"${chain_cpus}\"");
      for (const Param& entry : n.items()) {
        const int cpu = static_cast<int>(entry.integer(0, CPU_SETSIZE - 1));
        if (!addCpu(s, cpu, entry.where())) entry.fail("CPU " + std::to_string(cpu) + " listed twice");
      }
    }
    if (const Param n = m.find("mlockall")) s.mlockall = n.choice<bool>({{"true", true}, {"false", false}});
    return s;
  }

  void loadEnv(const Param& node, std::vector<std::pair<std::string, std::string>>& out) const {
    if (!node.isMap()) node.fail("expected a mapping of environment variable to value");
    for (const auto& [name, value] : node.entries()) {
      const Param key = value.keyPlace();
      if (!isIdentifier(name)) key.fail("'" + name + "' is not an environment variable name");
      if (name == kDomainEnv || name == kQosEnv || name == kRunDirEnv) {
        key.fail(name +
                 " is set by the launcher (from the domain variable, qos_profiles_file and the run dir)");
      }
      if (name == kMlockallEnv) key.fail(name + " is set by the launcher (from scheduling.mlockall)");
      if (name == kSecurityDirEnv) {
        key.fail(name + " is set by the launcher (from the security and security_dir variables)");
      }
      const std::string text = value.text();
      checkTemplate(value, text);
      out.emplace_back(name, text);
    }
  }

  Profile loadRoot(const Param& root) {
    Profile p;
    p.file = file_;
    root.allowOnly({"version", "name", "description", "variables", "run_dir", "qos_profiles_file", "env",
                    "defaults", "processes"});
    const Param version = root.find("version");
    if (!version) version.fail("missing required key 'version' (use version: 1)");
    version.integer(1, 1);
    if (const Param n = root.find("name")) p.name = n.text();
    if (const Param n = root.find("description")) p.description = n.text();
    if (const Param n = root.find("variables")) loadVariables(n, p);

    p.run_dir = "runs/${utc_timestamp}";
    if (const Param n = root.find("run_dir")) {
      p.run_dir = n.nonEmptyText();
      checkTemplate(n, p.run_dir, false);
    }
    p.qos_profiles_file = "../qos/toro_qos.xml";
    if (const Param n = root.find("qos_profiles_file")) {
      p.qos_profiles_file = n.nonEmptyText();
      checkTemplate(n, p.qos_profiles_file);
    }
    if (const Param n = root.find("env")) loadEnv(n, p.env);

    ProcessSpec defaults;
    if (const Param d = root.find("defaults")) {
      d.allowOnly({"start_delay_ms", "stop_timeout_ms", "restart", "max_restarts", "restart_delay_ms"});
      loadProcessSettings(d, defaults);
    }

    const Param procs = root.find("processes");
    if (!procs) procs.fail("missing required key 'processes'");
    if (!procs.isList() || procs.items().empty()) procs.fail("expected a non-empty list of processes");
    for (const Param& item : procs.items()) {
      item.allowOnly({"name", "exe", "args", "env", "when", "role", "start_delay_ms", "stop_timeout_ms",
                      "restart", "max_restarts", "restart_delay_ms", "scheduling", "description"});
      ProcessSpec s = defaults;
      const Param name = item.at("name");
      s.name = name.text();
      static const std::regex kNameRe("[A-Za-z0-9_][A-Za-z0-9_.-]*");
      if (!std::regex_match(s.name, kNameRe))
        name.fail("'" + s.name + "' is not a valid process name ([A-Za-z0-9_.-], used for file names)");
      if (s.name == "toro_launch") name.fail("'toro_launch' is reserved for the launcher's own log");
      if (p.findProcess(s.name)) name.fail("process name '" + s.name + "' used twice");
      const Param m = item.labelled(s.name);  // "processes[i] (name)" in messages
      s.where = m.where();
      const Param exe = m.at("exe");
      s.exe = exe.nonEmptyText();
      checkTemplate(exe, s.exe);
      if (const Param a = m.find("args")) {
        if (!a.isList()) a.fail("expected a list of arguments");
        for (const Param& arg : a.items()) {
          s.args.push_back(arg.text());
          checkTemplate(arg, s.args.back());
        }
      }
      if (const Param e = m.find("env")) loadEnv(e, s.env);
      if (const Param w = m.find("when")) {
        if (w.isList()) {
          for (const Param& term : w.items()) s.when.push_back(parseCondition(term, p));
        } else {
          s.when.push_back(parseCondition(w, p));
        }
      }
      if (const Param r = m.find("role"))
        s.role = r.choice<Role>({{"main", Role::kMain}, {"service", Role::kService}});
      loadProcessSettings(m, s);
      if (const Param n = m.find("scheduling")) {
        s.scheduling = loadScheduling(n);
        if (!p.findVariable(kRealtimeSchedulingVariable)) {
          n.fail(std::string("scheduling entries are switched on by the variable '") +
                 kRealtimeSchedulingVariable +
                 "': declare it in variables: as {default: off, choices: [on, off]}");
        }
      }
      if (const Param d = m.find("description")) s.description = d.text();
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

// `cpus: "${...}"` of process `name` resolved into sched.cpus: comma-separated CPU indices, each once;
// empty (or blanks): not pinned.
void templateCpus(const std::string& name, const Values& values, SchedulingSpec& sched) {
  const std::string where = sched.cpus_template_where;
  const std::string text = substitute(sched.cpus_template, values, where);
  const auto fail = [&](const std::string& problem) {
    throw ProfileError(where + ": process '" + name + "': cpus \"" + sched.cpus_template + "\" is '" + text +
                       "': " + problem + " (expected CPU indices separated by ',', or \"\" for not pinned)");
  };
  sched.cpus.clear();
  sched.cpu_where.clear();
  const auto trim = [](const std::string& t) {
    const auto first = t.find_first_not_of(" \t");
    return first == std::string::npos ? std::string()
                                      : t.substr(first, t.find_last_not_of(" \t") - first + 1);
  };
  if (trim(text).empty()) return;
  for (std::size_t begin = 0;;) {
    const std::size_t comma = text.find(',', begin);
    const std::string item =
        trim(text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    int cpu = -1;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), cpu);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size() || cpu < 0 ||
        cpu >= CPU_SETSIZE)
      fail("'" + item + "' is not a CPU index in [0, " + std::to_string(CPU_SETSIZE - 1) + "]");
    if (!addCpu(sched, cpu, where)) fail("CPU " + item + " listed twice");
    if (comma == std::string::npos) return;
    begin = comma + 1;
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
    SchedulingSpec sched = *s.scheduling;
    if (!sched.cpus_template.empty()) templateCpus(s.name, values, sched);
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
