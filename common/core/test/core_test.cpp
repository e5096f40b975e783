#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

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
  EXPECT_EQ(o->mode, toro::RunMode::Realtime);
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
    EXPECT_NE(std::string(e.what()).find("--set resend_ms=0: expected a number in [1"), std::string::npos) << e.what();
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

}  // namespace
