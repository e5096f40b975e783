#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "toro/core/json_number.hpp"
#include "toro/core/node_options.hpp"
#include "toro/core/step_stats.hpp"

namespace {

std::optional<toro::NodeOptions> parse(std::vector<std::string> args, bool bridge = false) {
  std::vector<char*> argv;
  static std::string prog = "test_node";
  argv.push_back(prog.data());
  for (auto& a : args) argv.push_back(a.data());
  return toro::parseNodeOptions("test_node", static_cast<int>(argv.size()), argv.data(), bridge);
}

TEST(CoreNodeOptions, ParsesModeDomainAndTicks) {
  auto o = parse({"--mode", "realtime", "--domain", "42", "--ticks", "500", "--run-dir", "/tmp/x"}, true);
  ASSERT_TRUE(o);
  EXPECT_EQ(o->mode, toro::RunMode::kRealtime);
  EXPECT_EQ(o->domain, 42);
  EXPECT_EQ(o->ticks, 500u);
  EXPECT_EQ(o->run_dir, "/tmp/x");
}

TEST(CoreNodeOptions, DomainFromEnvironmentAndValidation) {
  setenv("TORO_DOMAIN_ID", "17", 1);
  EXPECT_EQ(parse({})->domain, 17);
  setenv("TORO_DOMAIN_ID", "banana", 1);
  try {
    parse({});
    FAIL() << "expected a bad TORO_DOMAIN_ID to throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("TORO_DOMAIN_ID"), std::string::npos);
  }
  setenv("TORO_DOMAIN_ID", "300", 1);
  EXPECT_THROW(parse({}), std::invalid_argument);
  unsetenv("TORO_DOMAIN_ID");
  EXPECT_EQ(parse({})->domain, 0);
}

TEST(CoreNodeOptions, RejectsBadFlags) {
  EXPECT_THROW(parse({"--mode", "fast"}), std::invalid_argument);
  EXPECT_THROW(parse({"--domain", "-1"}), std::invalid_argument);
  EXPECT_THROW(parse({"--ticks", "10"}, false), std::invalid_argument);  // only bridges take --ticks
  EXPECT_THROW(parse({"--set", "novalue"}), std::invalid_argument);
  EXPECT_THROW(parse({"--unknown"}), std::invalid_argument);
}

TEST(CoreNodeOptions, SettingNumbersAreWholeFiniteAndInRange) {
  EXPECT_EQ(toro::parseFiniteNumber("2.5"), 2.5);
  EXPECT_EQ(toro::parseFiniteNumber("-1e3"), -1000.0);
  for (const char* bad : {"", "abc", "1.5x", " ", "nan", "inf", "-inf", "1e999"}) {
    EXPECT_FALSE(toro::parseFiniteNumber(bad).has_value()) << "'" << bad << "'";
  }
  EXPECT_EQ(toro::settingNumber("resend_ms", "100", 1, 10000), 100.0);
  try {
    toro::settingNumber("resend_ms", "0", 1, 10000);
    FAIL() << "out of range accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--set resend_ms=0: expected a number in [1"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(toro::settingNumber("resend_ms", "", 0, 10), std::invalid_argument);
  EXPECT_THROW(toro::settingNumber("resend_ms", "5ms", 0, 10), std::invalid_argument);
}

TEST(CoreStepStats, PercentilesOfKnownDistribution) {
  toro::StepStats s;
  for (int i = 1; i <= 1000; ++i) s.record(i * 1000);  // 1..1000 us
  const auto sum = s.summarize();
  EXPECT_EQ(sum.count, 1000u);
  EXPECT_NEAR(sum.p50_us, 500.0, 1.5);
  EXPECT_NEAR(sum.p99_us, 990.0, 1.5);
  EXPECT_DOUBLE_EQ(sum.max_us, 1000.0);
}

TEST(CoreStepStats, WindowForgetsOldSamplesButMaxEverRemembers) {
  toro::StepStats s;
  s.record(1'000'000);  // 1 ms outlier
  for (std::size_t i = 0; i < toro::StepStats::kWindow; ++i) s.record(1000);
  EXPECT_DOUBLE_EQ(s.summarize().max_us, 1.0);
  EXPECT_DOUBLE_EQ(s.maxEverUs(), 1000.0);
}

TEST(CoreStepStats, OneStepInSevenCarriesItsCpuTimeLessTheClockOverhead) {
  toro::StepStats s;
  std::uint64_t due = 0;
  for (std::uint64_t i = 0; i < 10 * toro::StepStats::kCpuSampleEvery; ++i) {
    const bool sampled = s.cpuSampleDue();
    EXPECT_EQ(sampled, i % toro::StepStats::kCpuSampleEvery == 0) << "step " << i;
    due += sampled ? 1 : 0;
    s.record(2000, sampled ? 1000 : -1);
  }
  EXPECT_EQ(due, 10u);
  EXPECT_EQ(s.cpuCount(), 10u);
  EXPECT_EQ(s.count(), 10 * toro::StepStats::kCpuSampleEvery);
  EXPECT_EQ(s.totalCpuNs(), 10'000) << "only the sampled steps' CPU is summed";
  EXPECT_EQ(s.totalNs(), static_cast<std::int64_t>(20'000 * toro::StepStats::kCpuSampleEvery));
  // The clock reads' own part comes off each CPU time (never below 0), not off the wall-clock duration.
  s.setCpuClockOverheadNs(300);
  s.record(2000, 1000);
  s.record(2000, 100);
  EXPECT_EQ(s.totalCpuNs(), 10'700);
  EXPECT_EQ(s.cpuCount(), 12u);
  EXPECT_EQ(s.totalNs(), static_cast<std::int64_t>(20'000 * toro::StepStats::kCpuSampleEvery) + 4000);
  EXPECT_GE(toro::measureThreadCpuClockOverheadNs(), 0);
}

TEST(CoreSettings, EachKeyIsCheckedAndUnknownKeysNameTheKnownOnes) {
  double wait = 0;
  std::string source, path;
  toro::Settings s("proc");
  s.number("wait_ms", 0, 100, "ms", [&](double v) { wait = v; })
      .choice("source", {"estimate", "truth"}, [&](const std::string& v) { source = v; })
      .text("urdf", [&](const std::string& v) { path = v; });
  s.apply({"wait_ms=12.5", "source=truth", "urdf=/x.urdf"});
  EXPECT_DOUBLE_EQ(wait, 12.5);
  EXPECT_EQ(source, "truth");
  EXPECT_EQ(path, "/x.urdf");
  auto message = [&](const std::string& kv) {
    try {
      s.apply({kv});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("wait_ms=101"), "--set wait_ms=101: expected a number in [0, 100] ms");
  EXPECT_EQ(message("wait_ms=nan"), "--set wait_ms=nan: expected a number in [0, 100] ms");
  EXPECT_EQ(message("source=guess"), "--set source=guess: expected one of 'estimate', 'truth'");
  EXPECT_EQ(message("urdf="), "--set urdf=: expected a value");
  EXPECT_EQ(message("speed=3"), "--set speed: unknown proc setting (known: wait_ms, source, urdf)");
  EXPECT_DOUBLE_EQ(wait, 12.5);  // nothing bad was applied
}

TEST(CoreSettings, TheCommandDelayIsTheLockstepSettingAndOneInRealtime) {
  std::uint64_t delay = 7;
  toro::Settings s("proc");
  toro::addLockstepCommandDelay(s, delay);
  s.apply({"lockstep_command_delay=0"});
  EXPECT_EQ(delay, 0u);
  s.apply({"lockstep_command_delay=1"});
  EXPECT_EQ(delay, 1u);
  EXPECT_THROW(s.apply({"lockstep_command_delay=2"}), std::invalid_argument);
  EXPECT_EQ(toro::commandDelayTicks(toro::RunMode::kLockstep, 0), 0u);
  EXPECT_EQ(toro::commandDelayTicks(toro::RunMode::kLockstep, 1), 1u);
  EXPECT_EQ(toro::commandDelayTicks(toro::RunMode::kRealtime, 0), 1u);
}

TEST(CoreScenario, NameOrFileStemAndTheServiceConfigFile) {
  EXPECT_EQ(toro::scenarioName("wall"), "wall");
  EXPECT_EQ(toro::scenarioName("sim_bridge/config/scenarios/chair.yaml"), "chair");
  EXPECT_EQ(toro::scenarioName("hardware_like.yaml"), "hardware_like");
  EXPECT_THROW(toro::scenarioName("a b"), std::invalid_argument);
  EXPECT_THROW(toro::scenarioName(""), std::invalid_argument);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "toro_core_scenario_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "wall.yaml") << "x: 1\n";
  toro::NodeOptions o;
  o.scenario = "wall";
  EXPECT_EQ(toro::serviceConfigPath(o, dir.string(), "default.yaml"), (dir / "wall.yaml").string());
  o.scenario = "chair";  // no own file: the default
  EXPECT_EQ(toro::serviceConfigPath(o, dir.string(), "default.yaml"), (dir / "default.yaml").string());
  // Without a default the scenario's file is named as it is (its reader then says it is missing).
  EXPECT_EQ(toro::serviceConfigPath(o, dir.string()), (dir / "chair.yaml").string());
  o.config = "/given.yaml";
  EXPECT_EQ(toro::serviceConfigPath(o, dir.string()), "/given.yaml");
  std::filesystem::remove_all(dir);
}

}  // namespace

TEST(CoreJsonNumber, FirstKeyAtAnyDepthAndNothingForMissingOrNonNumbers) {
  const std::string json = R"({"a": {"step_time_us_p50": 12.5}, "b": null, "step_time_us_p50": 3})";
  ASSERT_TRUE(toro::jsonNumber(json, "step_time_us_p50").has_value());
  EXPECT_EQ(*toro::jsonNumber(json, "step_time_us_p50"), 12.5);
  EXPECT_FALSE(toro::jsonNumber(json, "b").has_value()) << "null is not a number";
  EXPECT_FALSE(toro::jsonNumber(json, "c").has_value());
}
