// Profile loading, validation, variable resolution, substitution and `when:` filtering.
#include <gtest/gtest.h>

#include <algorithm>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "toro/testing/files.hpp"
#include "toro_launch/profile.hpp"

namespace fs = std::filesystem;
using namespace toro::launch;

namespace {

const fs::path kToroProfile = fs::path(TORO_DEPLOY_PROFILES) / "toro.yaml";

using toro::testing::TempDir;

LaunchOptions optionsWith(std::vector<std::pair<std::string, std::string>> sets = {}) {
  LaunchOptions o;
  for (auto& [k, v] : sets) o.assignments.push_back({k, v, "--set " + k + "=" + v});
  o.bin_dir = "/opt/toro/bin";
  o.utc_timestamp = "20260101T000000Z";
  return o;
}

std::vector<std::string> names(const ResolvedLaunch& r) {
  std::vector<std::string> n;
  for (const auto& p : r.processes) n.push_back(p.name);
  return n;
}

const ResolvedProcess& process(const ResolvedLaunch& r, const std::string& name) {
  for (const auto& p : r.processes)
    if (p.name == name) return p;
  throw std::runtime_error("no process " + name);
}

std::string envOf(const std::vector<std::pair<std::string, std::string>>& env, const std::string& key) {
  for (const auto& [k, v] : env)
    if (k == key) return v;
  return "(unset)";
}

// The error message of loading `yaml`, or "" when it loads.
std::string loadError(const TempDir& dir, const std::string& yaml) {
  const fs::path file = dir.write("bad.yaml", yaml);
  try {
    loadProfile(file);
  } catch (const ProfileError& e) {
    return e.what();
  }
  return "";
}

const char* k_minimal = R"(version: 1
variables:
  domain: {default: 0, type: int}
processes:
  - name: a
    exe: a
)";

}  // namespace

TEST(Profile, ToroProfileSimSelectsSimBridgeAsMainAndServicesFirst) {
  const Profile p = loadProfile(kToroProfile);
  const ResolvedLaunch r = resolveLaunch(p, optionsWith(), {});
  EXPECT_EQ(names(r), (std::vector<std::string>{"state_estimator", "dcm_planner", "cam_optimizer", "wbc",
                                                "sim_bridge"}));
  const auto& bridge = process(r, "sim_bridge");
  EXPECT_EQ(bridge.role, Role::kMain);
  EXPECT_EQ(bridge.exe, fs::path("/opt/toro/bin/sim_bridge"));
  const std::string run_dir =
      fs::absolute("runs/20260101T000000Z_sim_stand_lockstep").lexically_normal().string();
  EXPECT_EQ(bridge.argv, (std::vector<std::string>{"/opt/toro/bin/sim_bridge",
                                                   "--domain",
                                                   "0",
                                                   "--mode",
                                                   "lockstep",
                                                   "--run-dir",
                                                   run_dir,
                                                   "--scenario",
                                                   "stand",
                                                   "--ticks",
                                                   "0",
                                                   "--set",
                                                   "plant=bullet",
                                                   "--set",
                                                   "push=none",
                                                   "--set",
                                                   "realtime_max_lag=3",
                                                   "--set",
                                                   "lockstep_command_delay=1",
                                                   "--set",
                                                   "start_com_dx=0",
                                                   "--set",
                                                   "mass_scale=1",
                                                   "--set",
                                                   "com_offset=0,0,0",
                                                   "--set",
                                                   "friction=scenario",
                                                   "--set",
                                                   "sensor_noise=config"}));
  // dcm_planner: --config "" = the scenario's planner file (planner_config).
  const auto& planner = process(r, "dcm_planner");
  ASSERT_GE(planner.argv.size(), 2u);
  EXPECT_EQ(planner.argv[planner.argv.size() - 2], "--config");
  EXPECT_EQ(planner.argv.back(), "");
  ASSERT_EQ(r.skipped.size(), 4u);
  EXPECT_EQ(r.skipped[0].name, "discovery_server");
  EXPECT_EQ(r.skipped[1].name, "drive_emulator");
  EXPECT_EQ(r.skipped[2].name, "pd_hold");
  EXPECT_EQ(r.skipped[3].name, "hw_bridge");
  EXPECT_EQ(envOf(r.env, "TORO_DOMAIN_ID"), "0");
  EXPECT_EQ(envOf(r.env, "TORO_RUN_DIR"), run_dir);
  EXPECT_EQ(envOf(r.env, "FASTRTPS_DEFAULT_PROFILES_FILE"),
            (kToroProfile.parent_path() / "../qos/toro_qos.xml").lexically_normal().string());
}

TEST(Profile, ToroProfilePassesTheCampaignKnobsToSimBridgeAndThePlannerConfigToDcmPlanner) {
  const Profile p = loadProfile(kToroProfile);
  const ResolvedLaunch r =
      resolveLaunch(p,
                    optionsWith({{"planner_config", "/tmp/run/dcm_planner_fixed_time.yaml"},
                                 {"start_com_dx", "-0.03"},
                                 {"mass_scale", "1.1"},
                                 {"com_offset", "0.01,0,-0.02"},
                                 {"friction", "0.5"},
                                 {"sensor_noise", "2"}}),
                    {});
  const auto& planner = process(r, "dcm_planner").argv;
  const auto config = std::find(planner.begin(), planner.end(), "--config");
  ASSERT_NE(config, planner.end());
  ASSERT_NE(config + 1, planner.end());
  EXPECT_EQ(*(config + 1), "/tmp/run/dcm_planner_fixed_time.yaml");
  const auto& bridge = process(r, "sim_bridge").argv;
  for (const char* kv : {"start_com_dx=-0.03", "mass_scale=1.1", "com_offset=0.01,0,-0.02", "friction=0.5",
                         "sensor_noise=2"}) {
    const auto it = std::find(bridge.begin(), bridge.end(), kv);
    ASSERT_NE(it, bridge.end()) << kv;
    EXPECT_EQ(*(it - 1), "--set") << kv;
  }
}

TEST(Profile, ToroProfileCanSelectsDriveEmulatorFirstAndHwBridgeLast) {
  const Profile p = loadProfile(kToroProfile);
  const ResolvedLaunch r =
      resolveLaunch(p, optionsWith({{"bridge", "can"}, {"mode", "realtime"}, {"ticks", "500"}}), {});
  EXPECT_EQ(names(r), (std::vector<std::string>{"drive_emulator", "state_estimator", "dcm_planner",
                                                "cam_optimizer", "wbc", "hw_bridge"}));
  const auto& bridge = process(r, "hw_bridge");
  EXPECT_EQ(bridge.role, Role::kMain);
  // --ticks 500 --config "" (the shipped bus file) --set realtime_max_lag=3
  const auto after = [](const std::vector<std::string>& argv, const std::string& flag) {
    const auto it = std::find(argv.begin(), argv.end(), flag);
    return it == argv.end() || it + 1 == argv.end() ? std::string("<missing>") : *(it + 1);
  };
  EXPECT_EQ(after(bridge.argv, "--ticks"), "500");
  EXPECT_EQ(after(bridge.argv, "--config"), "");
  EXPECT_EQ(bridge.argv.back(), "realtime_max_lag=3");
  EXPECT_EQ(bridge.argv[4], "realtime");
  // One bus plan for both ends of the buses.
  const ResolvedLaunch custom = resolveLaunch(
      p, optionsWith({{"bridge", "can"}, {"mode", "realtime"}, {"bus_file", "/x/buses.yaml"}}), {});
  EXPECT_EQ(after(process(custom, "hw_bridge").argv, "--config"), "/x/buses.yaml");
  EXPECT_EQ(after(process(custom, "drive_emulator").argv, "--config"), "/x/buses.yaml");
  EXPECT_EQ(process(r, "wbc").role, Role::kService);
}

// Two computers: the robot's runs the discovery server (first) and the bridge; the control PC the four
// services and no main process; every process of both is a client of the same server.
TEST(Profile, ToroProfileSplitsAcrossTwoHostsWithADiscoveryServer) {
  const Profile p = loadProfile(kToroProfile);
  const auto split = [&](const std::string& host) {
    return resolveLaunch(p,
                         optionsWith({{"host", host},
                                      {"discovery", "server"},
                                      {"discovery_address", "10.1.2.3"},
                                      {"discovery_port", "12000"}}),
                         {});
  };
  const ResolvedLaunch robot = split("robot");
  const ResolvedLaunch control = split("control");
  EXPECT_EQ(names(robot), (std::vector<std::string>{"discovery_server", "sim_bridge"}));
  EXPECT_EQ(names(control),
            (std::vector<std::string>{"state_estimator", "dcm_planner", "cam_optimizer", "wbc"}));
  EXPECT_EQ(process(robot, "discovery_server").argv,
            (std::vector<std::string>{"/usr/bin/fast-discovery-server", "-i", "0", "-l", "10.1.2.3", "-p",
                                      "12000"}));
  for (const auto* r : {&robot, &control}) {
    EXPECT_EQ(envOf(r->env, "TORO_DDS_DISCOVERY"), "server");
    EXPECT_EQ(envOf(r->env, "TORO_DDS_DISCOVERY_SERVER"), "10.1.2.3:12000");
  }
  for (const auto& proc : control.processes) EXPECT_EQ(proc.role, Role::kService) << proc.name;
  // From systemd's toro.env; the CAN robot keeps its drive emulator, the control PC runs pd_hold.
  const ResolvedLaunch can_robot = resolveLaunch(p, optionsWith({{"bridge", "can"}}),
                                                 {{"TORO_HOST", "robot"}, {"TORO_DISCOVERY", "server"}});
  EXPECT_EQ(names(can_robot), (std::vector<std::string>{"discovery_server", "drive_emulator", "hw_bridge"}));
  EXPECT_EQ(names(resolveLaunch(p, optionsWith({{"host", "control"}, {"controller", "pd_hold"}}), {})),
            (std::vector<std::string>{"pd_hold"}));
  // One computer (the default): no server, the local participant profile.
  const ResolvedLaunch local = resolveLaunch(p, optionsWith(), {});
  EXPECT_EQ(envOf(local.env, "TORO_DDS_DISCOVERY"), "local");
}

TEST(Profile, DomainComesFromCommandLineThenEnvironmentThenDefault) {
  const Profile p = loadProfile(kToroProfile);
  EXPECT_EQ(envOf(resolveLaunch(p, optionsWith(), {{"TORO_DOMAIN_ID", "7"}}).env, "TORO_DOMAIN_ID"), "7");
  EXPECT_EQ(envOf(resolveLaunch(p, optionsWith({{"domain", "9"}}), {{"TORO_DOMAIN_ID", "7"}}).env,
                  "TORO_DOMAIN_ID"),
            "9");
  EXPECT_EQ(process(resolveLaunch(p, optionsWith(), {{"TORO_DOMAIN_ID", "12"}}), "wbc").argv[2], "12");
  try {
    resolveLaunch(p, optionsWith(), {{"TORO_DOMAIN_ID", "abc"}});
    FAIL() << "bad environment value accepted";
  } catch (const ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find("environment variable TORO_DOMAIN_ID"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("not an integer"), std::string::npos) << e.what();
  }
}

TEST(Profile, QosFileDefaultsNextToProfilesAndFollowsEnvironment) {
  const Profile p = loadProfile(kToroProfile);
  const ResolvedLaunch from_env =
      resolveLaunch(p, optionsWith(), {{"FASTRTPS_DEFAULT_PROFILES_FILE", "/etc/toro/qos/robot.xml"}});
  EXPECT_EQ(envOf(from_env.env, "FASTRTPS_DEFAULT_PROFILES_FILE"), "/etc/toro/qos/robot.xml");
  const ResolvedLaunch from_set = resolveLaunch(p, optionsWith({{"qos_file", "/srv/q.xml"}}), {});
  EXPECT_EQ(from_set.qos_profiles_file, fs::path("/srv/q.xml"));
}

TEST(Profile, SubstitutesVariablesSlugsAndDollarEscapes) {
  const std::map<std::string, std::string> v{{"a", "1"}, {"b", "scen/push recovery.yaml"}};
  EXPECT_EQ(substitute("${a}-${b:slug}-$$x-${a}", v, "ctx"), "1-push_recovery-$x-1");
  EXPECT_EQ(substitute("plain", v, "ctx"), "plain");
  EXPECT_THROW(substitute("${c}", v, "ctx"), ProfileError);
  EXPECT_EQ(slug("stand"), "stand");
  EXPECT_EQ(slug("/a/b/kneel to stand.yaml"), "kneel_to_stand");
  EXPECT_EQ(slug("x;rm -rf"), "x_rm_-rf");
}

TEST(Profile, DefaultRunDirUsesSluggedScenario) {
  const Profile p = loadProfile(kToroProfile);
  const ResolvedLaunch r = resolveLaunch(p, optionsWith({{"scenario", "/tmp/scen/push recovery.yaml"}}), {});
  EXPECT_EQ(r.run_dir, fs::absolute("runs/20260101T000000Z_sim_push_recovery_lockstep").lexically_normal());
  EXPECT_TRUE(r.run_dir_is_default);
  // The scenario itself is passed through untouched.
  EXPECT_EQ(process(r, "wbc").argv[8], "/tmp/scen/push recovery.yaml");
}

TEST(Profile, ExplicitRunDirAndForcedRestart) {
  const Profile p = loadProfile(kToroProfile);
  LaunchOptions o = optionsWith();
  o.run_dir = "/tmp/somewhere/run1";
  o.force_restart = {"wbc"};
  const ResolvedLaunch r = resolveLaunch(p, o, {});
  EXPECT_EQ(r.run_dir, fs::path("/tmp/somewhere/run1"));
  EXPECT_FALSE(r.run_dir_is_default);
  EXPECT_EQ(process(r, "wbc").restart, RestartPolicy::kOnFailure);
  EXPECT_EQ(process(r, "dcm_planner").restart, RestartPolicy::kNever);
  EXPECT_EQ(process(r, "wbc").argv[6], "/tmp/somewhere/run1");
}

TEST(Profile, ExeLookupAndPerProcessSettings) {
  TempDir dir;
  const fs::path f = dir.write("p.yaml", R"(version: 1
variables:
  domain: 3
defaults:
  stop_timeout_ms: 1234
  restart: on-failure
processes:
  - name: bare
    exe: tool
  - name: relative
    exe: ../bin/tool2
    restart: never
    stop_timeout_ms: 50
  - name: absolute
    exe: /usr/bin/env
    start_delay_ms: 10
    max_restarts: 5
    restart_delay_ms: 7
    env: {X: "d${domain}"}
)");
  const ResolvedLaunch r = resolveLaunch(loadProfile(f), optionsWith(), {});
  EXPECT_EQ(process(r, "bare").exe, fs::path("/opt/toro/bin/tool"));
  EXPECT_FALSE(process(r, "bare").exe_found);
  EXPECT_EQ(process(r, "relative").exe, (dir.path() / "../bin/tool2").lexically_normal());
  EXPECT_EQ(process(r, "absolute").exe, fs::path("/usr/bin/env"));
  EXPECT_TRUE(process(r, "absolute").exe_found);
  EXPECT_EQ(process(r, "bare").stop_timeout_ms, 1234);
  EXPECT_EQ(process(r, "bare").restart, RestartPolicy::kOnFailure);
  EXPECT_EQ(process(r, "relative").restart, RestartPolicy::kNever);
  EXPECT_EQ(process(r, "relative").stop_timeout_ms, 50);
  EXPECT_EQ(process(r, "absolute").start_delay_ms, 10);
  EXPECT_EQ(process(r, "absolute").max_restarts, 5);
  EXPECT_EQ(process(r, "absolute").restart_delay_ms, 7);
  EXPECT_EQ(envOf(process(r, "absolute").env, "X"), "d3");
  EXPECT_EQ(envOf(r.env, "TORO_DOMAIN_ID"), "3");
}

struct BadProfileCase {
  const char* label;
  const char* yaml;
  std::vector<std::string> expected;  // substrings of the message, besides the file name
};

class ProfileValidation : public ::testing::TestWithParam<BadProfileCase> {};

TEST_P(ProfileValidation, RejectsWithFileKeyAndProblem) {
  TempDir dir;
  const std::string msg = loadError(dir, GetParam().yaml);
  ASSERT_FALSE(msg.empty()) << GetParam().label << ": profile was accepted";
  EXPECT_EQ(msg.rfind((dir.path() / "bad.yaml").string(), 0), 0u) << msg;
  for (const auto& e : GetParam().expected)
    EXPECT_NE(msg.find(e), std::string::npos) << "missing '" << e << "' in: " << msg;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ProfileValidation,
    ::testing::Values(
        BadProfileCase{"unknown_top_key",
                       "version: 1\nprocesses: [{name: a, exe: a}]\nvariabels: {}\n",
                       {"bad.yaml:3:1: variabels: unknown key 'variabels'"}},
        BadProfileCase{"unknown_process_key",
                       "version: 1\nprocesses:\n  - name: a\n    exe: a\n    exe_name: b\n",
                       {"bad.yaml:5:5: processes[0].exe_name: unknown key"}},
        BadProfileCase{"missing_exe",
                       "version: 1\nprocesses:\n  - name: a\n",
                       {"processes[0] (a)", "missing required key 'exe'"}},
        BadProfileCase{"empty_exe",
                       "version: 1\nprocesses:\n  - {name: a, exe: ''}\n",
                       {"processes[0] (a).exe", "must not be empty"}},
        BadProfileCase{"missing_name",
                       "version: 1\nprocesses:\n  - exe: a\n",
                       {"processes[0]", "missing required key 'name'"}},
        BadProfileCase{"bad_name",
                       "version: 1\nprocesses:\n  - {name: 'a/b', exe: a}\n",
                       {"processes[0].name", "not a valid process name"}},
        BadProfileCase{"duplicate_name",
                       "version: 1\nprocesses:\n  - {name: a, exe: a}\n  - {name: a, exe: b}\n",
                       {"processes[1].name", "used twice"}},
        BadProfileCase{
            "undeclared_variable",
            "version: 1\nvariables: {mode: x}\nprocesses:\n  - {name: a, exe: a, args: [--x, '${nope}']}\n",
            {"processes[0] (a).args[1]", "undeclared variable '${nope}'", "mode"}},
        BadProfileCase{"unterminated_reference",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, args: ['${mode']}\n",
                       {"processes[0] (a).args[0]", "unterminated"}},
        BadProfileCase{"lone_dollar",
                       "version: 1\nprocesses:\n  - {name: a, exe: 'a$b'}\n",
                       {"processes[0] (a).exe", "lone '$'"}},
        BadProfileCase{
            "bad_modifier",
            "version: 1\nvariables: {m: x}\nprocesses:\n  - {name: a, exe: a, args: ['${m:upper}']}\n",
            {"args[0]", "unknown modifier ':upper'"}},
        BadProfileCase{"when_unknown_variable",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, when: 'brige == sim'}\n",
                       {"processes[0] (a).when", "undeclared variable 'brige'"}},
        BadProfileCase{"when_value_not_a_choice",
                       "version: 1\nvariables: {bridge: {default: sim, choices: [sim, can]}}\n"
                       "processes:\n  - {name: a, exe: a, when: [bridge == cam]}\n",
                       {"processes[0] (a).when[0]", "'cam'", "not one of bridge's choices (sim, can)"}},
        BadProfileCase{"when_unparsable",
                       "version: 1\nvariables: {b: x}\nprocesses:\n  - {name: a, exe: a, when: 'b = x'}\n",
                       {"when", "cannot parse condition 'b = x'"}},
        BadProfileCase{"bad_restart",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, restart: sometimes}\n",
                       {"processes[0] (a).restart", "invalid value 'sometimes' (expected never|on-failure)"}},
        BadProfileCase{"negative_timeout",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, stop_timeout_ms: -5}\n",
                       {"processes[0] (a).stop_timeout_ms", "-5 is out of range"}},
        BadProfileCase{"non_integer_delay",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, start_delay_ms: soon}\n",
                       {"processes[0] (a).start_delay_ms", "'soon' is not an integer"}},
        BadProfileCase{"bad_role",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, role: boss}\n",
                       {"processes[0] (a).role", "invalid value 'boss' (expected main|service)"}},
        BadProfileCase{"bad_defaults_key",
                       "version: 1\ndefaults: {role: main}\nprocesses:\n  - {name: a, exe: a}\n",
                       {"defaults.role", "unknown key"}},
        BadProfileCase{"default_not_a_choice",
                       "version: 1\nvariables:\n  bridge: {default: gazebo, choices: [sim, can]}\nprocesses: "
                       "[{name: a, exe: a}]\n",
                       {"variables.bridge.default", "'gazebo'", "not one of: sim, can"}},
        BadProfileCase{
            "int_default_not_int",
            "version: 1\nvariables:\n  ticks: {default: many, type: int}\nprocesses: [{name: a, exe: a}]\n",
            {"variables.ticks.default", "not an integer"}},
        BadProfileCase{
            "bad_variable_type",
            "version: 1\nvariables:\n  t: {default: 1, type: float}\nprocesses: [{name: a, exe: a}]\n",
            {"variables.t.type", "invalid value 'float'"}},
        BadProfileCase{"min_on_string",
                       "version: 1\nvariables:\n  t: {default: a, min: 1}\nprocesses: [{name: a, exe: a}]\n",
                       {"variables.t.min", "only allowed with type: int"}},
        BadProfileCase{"builtin_variable",
                       "version: 1\nvariables: {run_dir: x}\nprocesses: [{name: a, exe: a}]\n",
                       {"variables.run_dir", "built-in"}},
        BadProfileCase{"env_sets_launcher_variable",
                       "version: 1\nenv: {TORO_DOMAIN_ID: '3'}\nprocesses: [{name: a, exe: a}]\n",
                       {"env.TORO_DOMAIN_ID", "set by the launcher"}},
        BadProfileCase{"run_dir_refers_to_itself",
                       "version: 1\nrun_dir: 'runs/${run_dir}'\nprocesses: [{name: a, exe: a}]\n",
                       {"run_dir", "cannot refer to ${run_dir}"}},
        BadProfileCase{"args_not_a_list",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, args: --x}\n",
                       {"processes[0] (a).args", "expected a list"}},
        BadProfileCase{"arg_is_a_map",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, args: [{x: 1}]}\n",
                       {"processes[0] (a).args[0]", "expected a single value"}},
        BadProfileCase{"missing_version",
                       "processes: [{name: a, exe: a}]\n",
                       {"version", "missing required key 'version'"}},
        BadProfileCase{
            "wrong_version", "version: 2\nprocesses: [{name: a, exe: a}]\n", {"version", "out of range"}},
        BadProfileCase{
            "missing_processes", "version: 1\n", {"processes", "missing required key 'processes'"}},
        BadProfileCase{"empty_processes", "version: 1\nprocesses: []\n", {"processes", "non-empty list"}},
        BadProfileCase{"duplicate_key",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, exe: b}\n",
                       {"processes[0].exe", "key given twice"}},
        BadProfileCase{"scheduling_not_a_mapping",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: fifo}\n",
                       {"bad.yaml:4:35: processes[0] (a).scheduling: expected a mapping"}},
        BadProfileCase{"scheduling_empty",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {}}\n",
                       {"bad.yaml:4:35: processes[0] (a).scheduling: expected at least one of"}},
        BadProfileCase{"scheduling_unknown_key",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - name: a\n    exe: a\n    scheduling: {policy: fifo, priority: 5, nice: -5}\n",
                       {"bad.yaml:6:45: processes[0] (a).scheduling.nice: unknown key 'nice'",
                        "allowed: policy, priority, cpus, mlockall"}},
        BadProfileCase{
            "scheduling_bad_policy",
            "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
            "'off']}}\nprocesses:\n"
            "  - {name: a, exe: a, scheduling: {policy: rr, priority: 5}}\n",
            {"bad.yaml:4:44: processes[0] (a).scheduling.policy: invalid value 'rr' (expected fifo|other)"}},
        BadProfileCase{"scheduling_fifo_without_priority",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {policy: fifo}}\n",
                       {"processes[0] (a).scheduling: policy: fifo needs a priority (1..99)"}},
        BadProfileCase{"scheduling_priority_with_other",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {priority: 5}}\n",
                       {"processes[0] (a).scheduling.priority: only allowed with policy: fifo"}},
        BadProfileCase{"scheduling_priority_too_high",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {policy: fifo, priority: 100}}\n",
                       {"bad.yaml:4:60: processes[0] (a).scheduling.priority: 100 is out of range [1, 99]"}},
        BadProfileCase{"scheduling_priority_zero",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {policy: fifo, priority: 0}}\n",
                       {"processes[0] (a).scheduling.priority: 0 is out of range [1, 99]"}},
        BadProfileCase{"scheduling_priority_not_int",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {policy: fifo, priority: high}}\n",
                       {"processes[0] (a).scheduling.priority: 'high' is not an integer"}},
        BadProfileCase{"scheduling_cpus_not_a_list",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {cpus: 1}}\n",
                       {"processes[0] (a).scheduling.cpus: expected a non-empty list of CPU indices"}},
        BadProfileCase{"scheduling_cpus_empty",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {cpus: []}}\n",
                       {"processes[0] (a).scheduling.cpus: expected a non-empty list"}},
        BadProfileCase{"scheduling_cpu_negative",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {cpus: [0, -1]}}\n",
                       {"bad.yaml:4:46: processes[0] (a).scheduling.cpus[1]: -1 is out of range [0, 1023]"}},
        BadProfileCase{"scheduling_cpu_twice",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {cpus: [1, 1]}}\n",
                       {"processes[0] (a).scheduling.cpus[1]: CPU 1 listed twice"}},
        BadProfileCase{"scheduling_mlockall_not_bool",
                       "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', "
                       "'off']}}\nprocesses:\n"
                       "  - {name: a, exe: a, scheduling: {mlockall: yes}}\n",
                       {"processes[0] (a).scheduling.mlockall: invalid value 'yes' (expected true|false)"}},
        BadProfileCase{"scheduling_without_realtime_scheduling_variable",
                       "version: 1\nprocesses:\n  - {name: a, exe: a, scheduling: {mlockall: true}}\n",
                       {"bad.yaml:3:35: processes[0] (a).scheduling:", "variable 'realtime_scheduling'",
                        "{default: off, choices: [on, off]}"}},
        BadProfileCase{
            "realtime_scheduling_wrong_choices",
            "version: 1\nvariables:\n  realtime_scheduling: {default: 'yes', choices: ['yes', 'no']}\n"
            "processes: [{name: a, exe: a}]\n",
            {"bad.yaml:3:3: variables.realtime_scheduling:", "{default: off, choices: [on, off]}"}},
        BadProfileCase{
            "security_wrong_choices",
            "version: 1\nvariables:\n  security: {default: 'no', choices: ['yes', 'no']}\n"
            "processes: [{name: a, exe: a}]\n",
            {"bad.yaml:3:3: variables.security:", "DDS Security", "{default: off, choices: [on, off]}"}},
        BadProfileCase{"env_sets_security_dir",
                       "version: 1\nvariables: {domain: 0}\nenv: {TORO_DDS_SECURITY_DIR: /x}\n"
                       "processes: [{name: a, exe: a}]\n",
                       {"env.TORO_DDS_SECURITY_DIR", "is set by the launcher"}},
        BadProfileCase{
            "realtime_scheduling_without_choices",
            "version: 1\nvariables:\n  realtime_scheduling: 'off'\nprocesses: [{name: a, exe: a}]\n",
            {"variables.realtime_scheduling:", "must be declared as"}},
        BadProfileCase{
            "env_sets_mlockall",
            "version: 1\nprocesses: [{name: a, exe: a, env: {TORO_MLOCKALL: '1'}}]\n",
            {"processes[0] (a).env.TORO_MLOCKALL", "set by the launcher (from scheduling.mlockall)"}},
        BadProfileCase{
            "scheduling_in_defaults",
            "version: 1\nvariables: {realtime_scheduling: {default: 'off', choices: ['on', 'off']}}\n"
            "defaults: {scheduling: {mlockall: true}}\nprocesses:\n  - {name: a, exe: a}\n",
            {"defaults.scheduling", "unknown key"}},
        BadProfileCase{"yaml_syntax", "version: 1\nprocesses: [\n  {name: a\n", {"YAML syntax error"}},
        BadProfileCase{"not_a_mapping", "- just\n- a list\n", {"(top level)", "a profile is a mapping"}}),
    [](const ::testing::TestParamInfo<BadProfileCase>& info) { return std::string(info.param.label); });

TEST(Profile, BaseProfileIsOverriddenKeyByKey) {
  TempDir dir;
  dir.write("common.yaml", std::string(k_minimal) + "  - name: b\n    exe: b\n    when: 'domain == 0'\n");
  const fs::path child = dir.write("child.yaml", "base: common.yaml\nvariables:\n  domain: {default: 7}\n");
  const Profile p = loadProfile(child);
  EXPECT_EQ(p.file, child);
  ASSERT_NE(p.findVariable("domain"), nullptr);
  EXPECT_EQ(p.findVariable("domain")->default_value, "7");        // the child's
  EXPECT_EQ(p.findVariable("domain")->type, VariableType::kInt);  // the base's
  const ResolvedLaunch r = resolveLaunch(p, optionsWith(), {});
  EXPECT_EQ(names(r), std::vector<std::string>{"a"});  // b's when: no longer holds
  // An error in an inherited value names the base file.
  dir.write("broken.yaml", "version: 1\nprocesses: [{name: a, exe: a, max_restarts: -1}]\n");
  const std::string e = loadError(dir, "base: broken.yaml\n");
  EXPECT_EQ(e, (dir.path() / "broken.yaml").string() +
                   ":2:45: processes[0] (a).max_restarts: -1 is out of range [0, 1000]");
}

TEST(Profile, MissingFileIsNamed) {
  try {
    loadProfile("/nonexistent/dir/profile.yaml");
    FAIL() << "missing file accepted";
  } catch (const ProfileError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/dir/profile.yaml: cannot read profile file");
  }
}

TEST(Profile, ResolveRejectsBadCommandLineValues) {
  const Profile p = loadProfile(kToroProfile);
  auto error_of = [&](const LaunchOptions& o) -> std::string {
    try {
      resolveLaunch(p, o, {});
    } catch (const ProfileError& e) {
      return e.what();
    }
    return "";
  };
  std::string m = error_of(optionsWith({{"brigde", "sim"}}));
  EXPECT_NE(m.find("--set brigde=sim: profile"), std::string::npos) << m;
  EXPECT_NE(m.find("declares no variable 'brigde'"), std::string::npos) << m;
  m = error_of(optionsWith({{"bridge", "cam"}}));
  EXPECT_NE(m.find("--set bridge=cam: value 'cam' of variable 'bridge' is not one of: sim, can"),
            std::string::npos)
      << m;
  m = error_of(optionsWith({{"ticks", "-1"}}));
  EXPECT_NE(m.find("out of range [0, inf]"), std::string::npos) << m;
  m = error_of(optionsWith({{"domain", "233"}}));
  EXPECT_NE(m.find("233 of variable 'domain' is out of range [0, 232]"), std::string::npos) << m;
  m = error_of(optionsWith({{"mode", "lockstep"}, {"mode", "realtime"}}));
  EXPECT_NE(m.find("given twice"), std::string::npos) << m;
  LaunchOptions o = optionsWith();
  o.force_restart = {"wbcc"};
  m = error_of(o);
  EXPECT_NE(m.find("--restart wbcc: profile"), std::string::npos) << m;
  EXPECT_NE(m.find("has no process 'wbcc'"), std::string::npos) << m;
}

TEST(Profile, ResolveRejectsTwoActiveMainProcessesButAllowsExclusiveOnes) {
  TempDir dir;
  const fs::path f = dir.write("two.yaml", R"(version: 1
variables:
  domain: 0
  b: {default: x, choices: [x, y]}
processes:
  - {name: m1, exe: a, role: main, when: b == x}
  - {name: m2, exe: a, role: main}
)");
  const Profile p = loadProfile(f);
  try {
    resolveLaunch(p, optionsWith(), {});
    FAIL() << "two main processes accepted";
  } catch (const ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find("both 'm1' and 'm2' are role: main"), std::string::npos) << e.what();
  }
  const ResolvedLaunch r = resolveLaunch(p, optionsWith({{"b", "y"}}), {});
  EXPECT_EQ(names(r), std::vector<std::string>{"m2"});
  ASSERT_EQ(r.skipped.size(), 1u);
  EXPECT_EQ(r.skipped[0].reason, "when: b == x is false");
}

TEST(Profile, ResolveRequiresDomainVariable) {
  TempDir dir;
  const Profile p = loadProfile(dir.write("nodomain.yaml", "version: 1\nprocesses: [{name: a, exe: a}]\n"));
  EXPECT_THROW(resolveLaunch(p, optionsWith(), {}), ProfileError);
  const Profile ok = loadProfile(dir.write("ok.yaml", k_minimal));
  EXPECT_EQ(names(resolveLaunch(ok, optionsWith(), {})), std::vector<std::string>{"a"});
}

TEST(Profile, ToroProfileSchedulingIsOffByDefaultAndPutsTheChainAtOneFifoPriorityOnItsOwnCpu) {
  const Profile p = loadProfile(kToroProfile);
  const ResolvedLaunch off = resolveLaunch(p, optionsWith(), {});
  for (const auto& proc : off.processes) {
    EXPECT_FALSE(proc.scheduling) << proc.name;
    EXPECT_EQ(envOf(proc.env, "TORO_MLOCKALL"), "(unset)") << proc.name;
  }
  for (const char* bridge : {"sim", "can"}) {
    LaunchOptions o = optionsWith({{"realtime_scheduling", "on"}, {"bridge", bridge}});
    o.cpu_count = 2;  // the 2-core test machines: the bridge on CPU 0, the controllers on CPU 1
    const ResolvedLaunch on = resolveLaunch(p, o, {});
    const std::string main = std::string(bridge) == "sim" ? "sim_bridge" : "hw_bridge";
    ASSERT_TRUE(process(on, main).scheduling) << main;
    const int top = process(on, main).scheduling->priority;
    for (const auto& proc : on.processes) {
      ASSERT_TRUE(proc.scheduling) << proc.name;
      EXPECT_EQ(proc.scheduling->policy, SchedPolicy::kFifo) << proc.name;
      const std::vector<int> cpus = proc.name == main               ? std::vector<int>{0}
                                    : proc.name == "drive_emulator" ? std::vector<int>{}
                                                                    : std::vector<int>{1};
      EXPECT_EQ(proc.scheduling->cpus, cpus) << proc.name;
      EXPECT_TRUE(proc.scheduling->mlockall) << proc.name;
      EXPECT_EQ(envOf(proc.env, "TORO_MLOCKALL"), "1") << proc.name;
      // One priority for the whole tick chain (measured best on 2 cores, see toro.yaml), below 99.
      EXPECT_EQ(proc.scheduling->priority, top) << proc.name;
      EXPECT_LT(proc.scheduling->priority, 99) << proc.name;
    }
  }
  // The robot PC's isolated cores, or nothing pinned; a CPU the machine lacks names the process.
  LaunchOptions robot_pc =
      optionsWith({{"realtime_scheduling", "on"}, {"bridge_cpus", "2"}, {"chain_cpus", "3"}});
  robot_pc.cpu_count = 4;
  const ResolvedLaunch four = resolveLaunch(p, robot_pc, {});
  EXPECT_EQ(process(four, "sim_bridge").scheduling->cpus, std::vector<int>{2});
  EXPECT_EQ(process(four, "wbc").scheduling->cpus, std::vector<int>{3});
  LaunchOptions unpinned =
      optionsWith({{"realtime_scheduling", "on"}, {"bridge_cpus", ""}, {"chain_cpus", ""}});
  unpinned.cpu_count = 1;
  for (const auto& proc : resolveLaunch(p, unpinned, {}).processes)
    EXPECT_TRUE(proc.scheduling->cpus.empty()) << proc.name;
  LaunchOptions one_cpu = optionsWith({{"realtime_scheduling", "on"}});
  one_cpu.cpu_count = 1;
  try {
    resolveLaunch(p, one_cpu, {});
    FAIL() << "chain_cpus=1 accepted on a 1-CPU machine";
  } catch (const ProfileError& e) {
    EXPECT_NE(
        std::string(e.what()).find("process 'state_estimator' asks for CPU 1, which this machine does not "
                                   "have (it has 1 CPU: 0..0)"),
        std::string::npos)
        << e.what();
  }
  try {
    resolveLaunch(p, optionsWith({{"realtime_scheduling", "yes"}}), {});
    FAIL() << "realtime_scheduling=yes accepted";
  } catch (const ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find("'realtime_scheduling' is not one of: on, off"), std::string::npos)
        << e.what();
  }
}

// security=on gives every process its own identity folder and names the credentials script; off (the
// default) leaves the environment exactly as before.
TEST(Profile, ToroProfileSecurityGivesEachProcessItsIdentityFolderOnlyWhenOn) {
  const Profile p = loadProfile(kToroProfile);
  const ResolvedLaunch off = resolveLaunch(p, optionsWith(), {});
  EXPECT_TRUE(off.security_dir.empty());
  for (const auto& proc : off.processes)
    EXPECT_EQ(envOf(proc.env, "TORO_DDS_SECURITY_DIR"), "(unset)") << proc.name;
  for (const char* bridge : {"sim", "can"}) {
    const ResolvedLaunch on = resolveLaunch(
        p, optionsWith({{"security", "on"}, {"security_dir", "/etc/toro/security"}, {"bridge", bridge}}), {});
    EXPECT_EQ(on.security_dir, fs::path("/etc/toro/security"));
    EXPECT_EQ(on.security_setup,
              (kToroProfile.parent_path() / "../security/make_security.sh").lexically_normal());
    for (const auto& proc : on.processes) {
      EXPECT_EQ(envOf(proc.env, "TORO_DDS_SECURITY_DIR"), "/etc/toro/security/" + proc.name) << proc.name;
    }
  }
  // The folder may come from the environment (systemd's toro.env), relative to the current directory.
  const ResolvedLaunch env =
      resolveLaunch(p, optionsWith(), {{"TORO_SECURITY", "on"}, {"TORO_SECURITY_DIR", "creds"}});
  EXPECT_EQ(env.security_dir, (fs::current_path() / "creds").lexically_normal());
  const ResolvedLaunch no_setup =
      resolveLaunch(p, optionsWith({{"security", "on"}, {"security_setup", ""}}), {});
  EXPECT_TRUE(no_setup.security_setup.empty());
  try {
    resolveLaunch(p, optionsWith({{"security", "yes"}}), {});
    FAIL() << "security=yes accepted";
  } catch (const ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find("'security' is not one of: on, off"), std::string::npos) << e.what();
  }
}

// `cpus: "${var}"`: the list comes from a variable at launch, checked then (only with realtime scheduling).
TEST(Profile, SchedulingCpusFromAVariableAreCheckedAtLaunch) {
  TempDir dir;
  const fs::path f = dir.write("cpus.yaml", R"(version: 1
variables:
  domain: 0
  realtime_scheduling: {default: "off", choices: ["on", "off"]}
  where: {default: "0"}
processes:
  - name: a
    exe: a
    scheduling: {policy: fifo, priority: 40, cpus: "${where}"}
)");
  const Profile p = loadProfile(f);
  const auto cpusWith = [&](const std::string& where) {
    LaunchOptions o = optionsWith({{"realtime_scheduling", "on"}, {"where", where}});
    o.cpu_count = 4;
    return process(resolveLaunch(p, o, {}), "a").scheduling->cpus;
  };
  EXPECT_EQ(cpusWith("0"), std::vector<int>{0});
  EXPECT_EQ(cpusWith(" 3, 1 "), (std::vector<int>{3, 1}));
  EXPECT_TRUE(cpusWith("").empty());
  EXPECT_TRUE(cpusWith("  ").empty());
  const auto errorWith = [&](const std::string& where) {
    try {
      cpusWith(where);
    } catch (const ProfileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string at =
      f.string() + ":9:52: processes[0] (a).scheduling.cpus: process 'a': cpus \"${where}\" is '";
  EXPECT_EQ(errorWith("1,x"), at +
                                  "1,x': 'x' is not a CPU index in [0, 1023] (expected CPU indices separated "
                                  "by ',', or \"\" for not pinned)");
  EXPECT_NE(errorWith("1,").find("'' is not a CPU index"), std::string::npos) << errorWith("1,");
  EXPECT_NE(errorWith("-1").find("'-1' is not a CPU index"), std::string::npos) << errorWith("-1");
  EXPECT_NE(errorWith("2,2").find("CPU 2 listed twice"), std::string::npos) << errorWith("2,2");
  EXPECT_NE(errorWith("5").find("process 'a' asks for CPU 5, which this machine does not have"),
            std::string::npos)
      << errorWith("5");
  // Off: the template is not even expanded.
  EXPECT_FALSE(process(resolveLaunch(p, optionsWith({{"where", "x"}}), {}), "a").scheduling);
}

TEST(Profile, SchedulingEntriesAreParsedAndAppliedOnlyWithRealtimeSchedulingOn) {
  TempDir dir;
  const fs::path f = dir.write("rt.yaml", R"(version: 1
variables:
  domain: 0
  realtime_scheduling: {default: "off", choices: ["on", "off"]}
processes:
  - name: fast
    exe: a
    scheduling: {policy: fifo, priority: 40, cpus: [1, 0], mlockall: true}
  - name: pinned
    exe: a
    env: {X: y}
    scheduling:
      policy: other
      cpus: [1]
      mlockall: false
  - name: plain
    exe: a
)");
  const Profile p = loadProfile(f);
  ASSERT_TRUE(p.findProcess("fast")->scheduling);
  const SchedulingSpec& fast = *p.findProcess("fast")->scheduling;
  EXPECT_EQ(fast.policy, SchedPolicy::kFifo);
  EXPECT_EQ(fast.priority, 40);
  EXPECT_EQ(fast.cpus, (std::vector<int>{1, 0}));
  EXPECT_TRUE(fast.mlockall);
  EXPECT_FALSE(p.findProcess("plain")->scheduling);

  const ResolvedLaunch off = resolveLaunch(p, optionsWith(), {});
  for (const auto& proc : off.processes) EXPECT_FALSE(proc.scheduling) << proc.name;
  EXPECT_EQ(envOf(process(off, "fast").env, "TORO_MLOCKALL"), "(unset)");

  LaunchOptions o = optionsWith({{"realtime_scheduling", "on"}});
  o.cpu_count = 2;
  const ResolvedLaunch on = resolveLaunch(p, o, {});
  ASSERT_TRUE(process(on, "fast").scheduling);
  EXPECT_EQ(process(on, "fast").scheduling->priority, 40);
  EXPECT_EQ(envOf(process(on, "fast").env, "TORO_MLOCKALL"), "1");
  ASSERT_TRUE(process(on, "pinned").scheduling);
  EXPECT_EQ(process(on, "pinned").scheduling->policy, SchedPolicy::kOther);
  EXPECT_EQ(process(on, "pinned").scheduling->priority, 0);
  EXPECT_EQ(process(on, "pinned").scheduling->cpus, std::vector<int>{1});
  EXPECT_EQ(process(on, "pinned").env, (std::vector<std::pair<std::string, std::string>>{{"X", "y"}}));
  EXPECT_FALSE(process(on, "plain").scheduling);

  // A CPU the machine does not have: an error naming the file, line, key, process and value -- but
  // only when the entries are used.
  o.cpu_count = 1;
  try {
    resolveLaunch(p, o, {});
    FAIL() << "CPU 1 accepted on a 1-CPU machine";
  } catch (const ProfileError& e) {
    EXPECT_EQ(std::string(e.what()),
              f.string() +
                  ":8:53: processes[0] (fast).scheduling.cpus[0]: process 'fast' asks for CPU 1, "
                  "which this machine does not have (it has 1 CPU: 0..0)");
  }
  LaunchOptions off_one_cpu = optionsWith();
  off_one_cpu.cpu_count = 1;
  EXPECT_NO_THROW(resolveLaunch(p, off_one_cpu, {}));
}
