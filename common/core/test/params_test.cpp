// The parameter reader: typed values with ranges and units, strict keys, messages naming file + key +
// line, and `base:` inheritance.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include "toro/core/params.hpp"
#include "toro/testing/errors.hpp"

namespace toro::core {
namespace {

// The message of the ConfigError thrown by `f` ("" if none).
template <class F>
std::string errorOf(F&& f) {
  return toro::testing::errorMessageOf<ConfigError>(std::forward<F>(f));
}

std::string parseError(const std::string& text, void (*read)(const Param&)) {
  return errorOf([&] { read(parseParams(text, "p.yaml")); });
}

std::string writeFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/params_test/" + name;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
  return path;
}

TEST(Params, ValuesAreReadWithTheirTypes) {
  const Param p = parseParams(
      "gain: 2.5\ncount: 7\nflag: yes\nname: wall\nmode: fast\nv: [1, 2, 3]\nangle: 90\n"
      "joints: {b: 1, a: 2}\nlist: [x, y]\n",
      "p.yaml");
  EXPECT_EQ(p.at("gain").number(Range::above(0.0), units::kPerSecond), 2.5);
  EXPECT_EQ(p.at("count").integer(0, 10), 7);
  EXPECT_TRUE(p.at("flag").boolean());
  EXPECT_EQ(p.at("name").nonEmptyText(), "wall");
  enum class Mode { kSlow, kFast };
  EXPECT_EQ(p.at("mode").choice<Mode>({{"slow", Mode::kSlow}, {"fast", Mode::kFast}}), Mode::kFast);
  EXPECT_EQ(p.at("v").numbers<3>(), (std::array<double, 3>{1, 2, 3}));
  // The unit conversion is declared where the value is read: exactly value * (pi / 180).
  EXPECT_EQ(p.at("angle").number(Range::closed(-180, 180), units::kDegree), 90 * (M_PI / 180.0));
  const auto e = p.at("joints").entries();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].first, "b");  // file order
  EXPECT_EQ(e[1].second.path(), "joints.a");
  EXPECT_EQ(p.at("list").items()[1].path(), "list[1]");
  EXPECT_EQ(p.at("gain").line(), 1);
  EXPECT_EQ(p.at("count").line(), 2);
}

TEST(Params, OptionalKeysTakeTheirDefaults) {
  const Param p = parseParams("a: 1\n", "p.yaml");
  EXPECT_FALSE(p.find("b"));
  EXPECT_EQ(p.find("b").numberOr(4.5, Range::above(0)), 4.5);
  EXPECT_EQ(p.find("a").numberOr(4.5, Range::above(0)), 1.0);
  EXPECT_EQ(p.find("b").integerOr(3, 0, 5), 3);
  EXPECT_FALSE(p.find("b").booleanOr(false));
  EXPECT_EQ(p.find("b").path(), "b");
}

TEST(Params, EveryErrorNamesFileKeyAndLine) {
  struct Case {
    const char* text;
    void (*read)(const Param&);
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"a: 1\nb: 2\n",
       [](const Param& p) {
         p.allowOnly({"a", "c"});
       },
       "p.yaml: b (line 2): unknown key (allowed: a, c)"},
      {"s:\n  x: 1\n", [](const Param& p) { p.at("s").at("y"); },
       "p.yaml: s.y (line 2): required: missing required key"},
      {"a: [1]\n", [](const Param& p) { p.at("a").number(); }, "p.yaml: a (line 1): expected a number"},
      {"a: ten\n", [](const Param& p) { p.at("a").number(); },
       "p.yaml: a (line 1): expected a number, got 'ten'"},
      {"a: .nan\n", [](const Param& p) { p.at("a").number(); },
       "p.yaml: a (line 1): must be finite (got .nan)"},
      {"a: -.inf\n", [](const Param& p) { p.at("a").number(); }, "p.yaml: a (line 1): must be finite"},
      {"a: 2.5\n", [](const Param& p) { p.at("a").integer(0, 9); },
       "p.yaml: a (line 1): expected an integer, got '2.5'"},
      {"a: 12\n", [](const Param& p) { p.at("a").integer(0, 9); },
       "p.yaml: a (line 1): must be in [0, 9] (got 12)"},
      {"a: maybe\n", [](const Param& p) { p.at("a").boolean(); },
       "p.yaml: a (line 1): expected true or false, got 'maybe'"},
      {"a: {b: 1}\n", [](const Param& p) { p.at("a").text(); }, "p.yaml: a (line 1): expected a string"},
      {"a: ''\n", [](const Param& p) { p.at("a").nonEmptyText(); },
       "p.yaml: a (line 1): expected a non-empty string"},
      {"a: jump\n",
       [](const Param& p) {
         p.at("a").choice<int>({{"hold", 0}, {"walk", 1}});
       },
       "p.yaml: a (line 1): expected 'hold' or 'walk' (got 'jump')"},
      {"a: [1, 2]\n", [](const Param& p) { p.at("a").numbers<3>(Range::any(), units::kMeter); },
       "p.yaml: a (line 1): expected a list of 3 numbers [m]"},
      {"a: [1, -2, 3]\n", [](const Param& p) { p.at("a").numbers<3>(Range::atLeast(0), units::kNewton); },
       "p.yaml: a[1] (line 1): must be >= 0 [N] (got -2)"},
      {"a: 3\n", [](const Param& p) { p.at("a").at("b"); }, "p.yaml: a (line 1): expected a mapping"},
      {"a: 3\n", [](const Param& p) { p.at("a").items(); }, "p.yaml: a (line 1): expected a list"},
      {"a: far\n", [](const Param& p) { p.at("a").numberOrWord("hands"); },
       "p.yaml: a (line 1): expected a number or 'hands', got 'far'"},
      {"x: 1\nx: 2\n", [](const Param&) {}, "p.yaml: x (line 2): duplicate key (first given at line 1)"},
      {"- 1\n- 2\n", [](const Param&) {}, "p.yaml: <top level> (line 1): expected a mapping"},
      {"", [](const Param&) {}, "p.yaml: <top level>: file is empty"},
      {"a: [1\n", [](const Param&) {}, "p.yaml: YAML syntax error (line 2)"},
      {"a: 1\n", [](const Param& p) { p.at("a").fail("must exceed b"); },
       "p.yaml: a (line 1): must exceed b"},
  };
  for (const Case& c : cases) {
    const std::string m = parseError(c.text, c.read);
    EXPECT_NE(m.find(c.expect), std::string::npos) << "yaml:\n" << c.text << "\nerror: '" << m << "'";
  }
  EXPECT_EQ(errorOf([] { loadParams("/nonexistent/x.yaml", "the test file"); }),
            "/nonexistent/x.yaml: cannot open the test file");
}

TEST(Params, RangeEdgesAndUnitsInMessages) {
  const Param p = parseParams("zero: 0\nfifty: 50\nover: 50.5\nneg: -3\nangle: 200\n", "w.yaml");
  const Range gain = Range::openClosed(0, 50);
  EXPECT_EQ(p.at("fifty").number(gain, units::kPerSecond), 50.0);  // the closed end is in
  EXPECT_EQ(errorOf([&] { p.at("zero").number(gain, units::kPerSecond); }),
            "w.yaml: zero (line 1): must be > 0; must be in (0, 50] [1/s] (got 0)");
  EXPECT_EQ(errorOf([&] { p.at("neg").number(gain, units::kPerSecond); }),
            "w.yaml: neg (line 4): must be > 0; must be in (0, 50] [1/s] (got -3)");
  EXPECT_EQ(errorOf([&] { p.at("over").number(gain, units::kPerSecond); }),
            "w.yaml: over (line 3): must be <= 50; must be in (0, 50] [1/s] (got 50.5)");
  EXPECT_EQ(p.at("zero").number(Range::closed(0, 50)), 0.0);  // both ends in
  EXPECT_EQ(p.at("fifty").number(Range::closed(0, 50)), 50.0);
  EXPECT_EQ(errorOf([&] { p.at("over").number(Range::closed(0, 50), units::kSecond); }),
            "w.yaml: over (line 3): must be in [0, 50] [s] (got 50.5)");
  EXPECT_EQ(errorOf([&] { p.at("zero").number(Range::above(0), units::kNewton); }),
            "w.yaml: zero (line 1): must be > 0 [N] (got 0)");
  EXPECT_EQ(p.at("zero").number(Range::atLeast(0)), 0.0);
  EXPECT_EQ(errorOf([&] { p.at("neg").number(Range::atLeast(0)); }),
            "w.yaml: neg (line 4): must be >= 0 (got -3)");
  // The range applies to the value as written (degrees), the message quotes the file's unit.
  EXPECT_EQ(errorOf([&] { p.at("angle").number(Range::closed(-180, 180), units::kDegree); }),
            "w.yaml: angle (line 5): must be in [-180, 180] [deg] (got 200)");
  EXPECT_EQ(errorOf([&] { p.at("zero").integer(1, 100); }),
            "w.yaml: zero (line 1): must be in [1, 100] (got 0)");
  EXPECT_EQ(p.at("fifty").integer(1, 50), 50);
}

TEST(Params, BusFileStyleKeepsItsLayout) {
  auto err = [](const std::string& text, void (*read)(const Param&)) {
    return errorOf([&] { read(parseParams(text, "b.yaml", MessageStyle::kBusFile)); });
  };
  EXPECT_EQ(err("n: 130\n", [](const Param& p) { p.at("n").integer(1, 127); }),
            "b.yaml: n: 130 is out of range [1, 127] (line 1)");
  EXPECT_EQ(err("n: lots\n", [](const Param& p) { p.at("n").number(); }),
            "b.yaml: n: 'lots' is not a number (line 1)");
  EXPECT_EQ(err("n: can\n",
                [](const Param& p) {
                  p.at("n").choice<int>({{"socketcan", 0}, {"userspace", 1}});
                }),
            "b.yaml: n: 'can' is not one of socketcan, userspace (line 1)");
  EXPECT_EQ(err("a: 1\n", [](const Param& p) { p.at("b"); }), "b.yaml: b: missing required key (line 1)");
  EXPECT_NE(err("a: [1\n", [](const Param&) {}).find("b.yaml: <yaml>: parse error"), std::string::npos);
}

TEST(Params, ProfileStyleNamesLineAndColumnInTheLaunchersWording) {
  const Param p = parseParams("version: 1\nlist:\n  - {name: a, n: 100, mode: rr}\nwrong: 1\n1x: 2\n",
                              "l.yaml", MessageStyle::kProfile);
  const Param item = p.at("list").items().at(0);
  EXPECT_EQ(item.at("n").line(), 3);
  EXPECT_EQ(item.at("n").column(), 18);
  EXPECT_EQ(errorOf([&] {
              p.allowOnly({"version", "list", "1x"});
            }),
            "l.yaml:4:1: wrong: unknown key 'wrong' (allowed: version, list, 1x)");  // schema order
  const Param named = item.labelled("a");
  EXPECT_EQ(named.at("n").where(), "l.yaml:3:18: list[0] (a).n");
  EXPECT_EQ(errorOf([&] { named.at("n").integer(1, 99); }),
            "l.yaml:3:18: list[0] (a).n: 100 is out of range [1, 99]");
  EXPECT_EQ(errorOf([&] { named.at("exe"); }), "l.yaml:3:5: list[0] (a): missing required key 'exe'");
  EXPECT_EQ(errorOf([&] {
              named.at("mode").choice<int>({{"fifo", 0}, {"other", 1}});
            }),
            "l.yaml:3:29: list[0] (a).mode: invalid value 'rr' (expected fifo|other)");
  EXPECT_EQ(errorOf([&] { p.at("list").text(); }),
            "l.yaml:3:3: list: expected a single value (string or number)");
  // A problem with a key is placed at the key, not at its value.
  EXPECT_EQ(errorOf([&] { p.at("1x").keyPlace().fail("bad name"); }), "l.yaml:5:1: 1x: bad name");
  EXPECT_EQ(errorOf([&] { parseParams("a: 1\na: 2\n", "d.yaml", MessageStyle::kProfile); }),
            "d.yaml:2:1: a: key given twice");
  EXPECT_EQ(errorOf([&] { parseParams("- 1\n", "t.yaml", MessageStyle::kProfile); }),
            "t.yaml:1:1: (top level): a profile is a mapping with keys version, variables, processes, ...");
  EXPECT_EQ(errorOf([&] { loadParams("/nonexistent/p.yaml", "profile file", MessageStyle::kProfile); }),
            "/nonexistent/p.yaml: cannot read profile file");
  EXPECT_NE(errorOf([&] {
              parseParams("a: [1\n", "s.yaml", MessageStyle::kProfile);
            }).find("s.yaml:2:1: YAML syntax error: "),
            std::string::npos);
}

TEST(Params, BaseFileValuesAreOverriddenKeyByKey) {
  writeFile("base/common.yaml",
            "name: common\ngain: 1.0\nsection:\n  a: 1\n  b: 2\n  inner: {x: 1, y: 2}\nlist: [1, 2, 3]\n");
  writeFile("base/middle.yaml", "base: common.yaml\nsection:\n  b: 20\n");
  const std::string top =
      writeFile("top.yaml", "base: base/middle.yaml\nname: top\nsection:\n  inner: {y: 5}\nlist: [9]\n");
  const Param p = loadParams(top, "the test file");
  EXPECT_FALSE(p.find("base"));
  EXPECT_EQ(p.at("name").text(), "top");
  EXPECT_EQ(p.at("gain").number(), 1.0);
  const Param s = p.at("section");
  EXPECT_EQ(s.at("a").number(), 1.0);
  EXPECT_EQ(s.at("b").number(), 20.0);  // the middle file's
  EXPECT_EQ(s.at("inner").at("x").number(), 1.0);
  EXPECT_EQ(s.at("inner").at("y").number(), 5.0);
  EXPECT_EQ(p.at("list").items().size(), 1u);  // lists are replaced whole
  // The base's key order is kept; an inherited value is located in the file that wrote it.
  EXPECT_EQ(p.entries().front().first, "name");
  EXPECT_NE(s.at("a").file().find("common.yaml"), std::string::npos);
  EXPECT_NE(s.at("b").file().find("middle.yaml"), std::string::npos);
  const std::string e = errorOf([&] { s.at("a").integer(5, 9); });
  EXPECT_NE(e.find("common.yaml: section.a (line 4): must be in [5, 9]"), std::string::npos) << e;
  const std::string u = errorOf([&] { p.allowOnly({"name", "section", "list"}); });
  EXPECT_NE(u.find("common.yaml: gain (line 2): unknown key"), std::string::npos) << u;
}

TEST(Params, BaseFileErrors) {
  writeFile("cycle_a.yaml", "base: cycle_b.yaml\n");
  writeFile("broken.yaml", "a: [1\n");
  struct Case {
    const char* file;
    const char* text;
    std::vector<std::string> expect;
  };
  const std::vector<Case> cases = {
      {"over.yaml",
       "base: nothere.yaml\na: 1\n",
       {"over.yaml: base (line 1): cannot open the base file ", "nothere.yaml"}},
      {"self.yaml", "base: self.yaml\n", {"self.yaml: base (line 1): base files form a cycle"}},
      {"cycle_b.yaml",
       "x: 1\nbase: cycle_a.yaml\n",
       {"cycle_a.yaml: base (line 1): base files form a cycle", "cycle_b.yaml -> "}},
      {"list.yaml", "base: [a.yaml]\n", {"list.yaml: base (line 1): expected a file name"}},
      {"child.yaml", "base: broken.yaml\n", {"broken.yaml: YAML syntax error"}},
  };
  for (const Case& c : cases) {
    const std::string path = writeFile(c.file, c.text);
    const std::string e = errorOf([&] { loadParams(path, "f"); });
    for (const auto& part : c.expect) EXPECT_NE(e.find(part), std::string::npos) << c.file << ": " << e;
  }
}

}  // namespace
}  // namespace toro::core
