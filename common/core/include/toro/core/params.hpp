#pragma once
// The one reader of the project's YAML parameter files (every configuration file: services, posture
// problems, simulator world, CAN bus plan). Strict: unknown keys are errors, values are typed and
// range-checked, units are declared where the value is read, and every error names the file, the dotted
// key path and the line, e.g.
//   "services/dcm_planner/config/wall.yaml: standup.push.acceleration (line 21): must be > 0; must be in
//    (0, 50] [m/s^2] (got -5)".
// Any file may start from another one with `base: OTHER.yaml` (path relative to the file that names it,
// recursive, cycles refused): the file's keys override the base's key by key inside mappings; lists and
// scalars are replaced whole. Start-up only: reading allocates and throws.
#include <array>
#include <cstddef>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace toro::core {

/// Thrown for every problem of a parameter file (unreadable file, YAML syntax, unknown, missing or
/// duplicate keys, wrong types, NaN/Inf, out-of-range values, bad `base:`). An invalid_argument: bad
/// input, so a node exits with code 2. The services' own error types are aliases of it.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The unit of a number as written in the file. `to_internal` converts the file's value to the one the
/// code uses (value * to_internal), e.g. degrees in the file, radians in the code. Range checks apply to
/// the value as written, and messages quote the unit.
struct Unit {
  std::string_view name;     // e.g. "deg"; empty: no unit shown
  double to_internal = 1.0;  // multiplies the value as written
};

namespace units {
inline constexpr Unit kNone{};
inline constexpr Unit kSecond{"s"};
inline constexpr Unit kMeter{"m"};
inline constexpr Unit kNewton{"N"};
inline constexpr Unit kKilogram{"kg"};
inline constexpr Unit kRadian{"rad"};
inline constexpr Unit kPerSecond{"1/s"};
inline constexpr Unit kRatio{"-"};
/// Degrees in the file, radians in the code.
inline constexpr Unit kDegree{"deg", 3.14159265358979323846 / 180.0};
}  // namespace units

/// The admissible values of a number: lo <= v (lo < v when lo_open) and v <= hi.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;

  static constexpr Range any() { return {}; }
  static constexpr Range closed(double lo, double hi) { return {lo, hi, false}; }     // [lo, hi]
  static constexpr Range openClosed(double lo, double hi) { return {lo, hi, true}; }  // (lo, hi]
  static constexpr Range above(double lo) { return {lo, Range{}.hi, true}; }          // (lo, inf)
  static constexpr Range atLeast(double lo) { return {lo, Range{}.hi, false}; }       // [lo, inf)
  bool contains(double v) const { return (lo_open ? v > lo : v >= lo) && v <= hi; }
};

/// How messages read. kStandard: "<file>: <key> (line N): <problem>". kBusFile: the CANopen bus file's
/// established messages "<file>: <key>: <problem> (line N)" with its wording of ranges ("130 is out of
/// range [1, 127]"), numbers and syntax errors, which hw_bridge's tooling and tests match. kProfile: the
/// launcher profile's established messages "<file>:<line>:<column>: <key>: <problem>" (the editor's
/// position of the value, or of the key for a problem with the key), with its wording ("unknown key 'k'
/// (allowed: ...)" in schema order, "invalid value 'x' (expected a|b)", "5 is out of range [1, 3]",
/// "<mapping>: missing required key 'k'"), which toro_launch's users and tests match.
enum class MessageStyle { kStandard, kBusFile, kProfile };

namespace detail {
struct ParamNode;
struct ParamDocument;
struct ParamPosition;
}  // namespace detail

/// One value of a parameter document (a mapping, a list, a scalar, null) with its key path, or the
/// absence of an optional key. Keeps the document alive.
class Param {
 public:
  /// False for an optional key that is not in the file (see find()).
  bool present() const { return node_ != nullptr; }
  explicit operator bool() const { return present(); }
  bool isNull() const;
  bool isMap() const;
  bool isList() const;

  const std::string& path() const { return path_; }  // dotted key path; "" for the document
  /// The file the value was written in (a base file for an inherited value); for relative paths.
  const std::string& file() const;
  int line() const;    // 1-based; 0 when unknown
  int column() const;  // 1-based; 0 when unknown
  /// The place of this value as messages name it, without the problem: "<file>: <key> (line N)", or
  /// "<file>:<line>:<column>: <key>" in MessageStyle::kProfile. For messages made later (e.g. when a
  /// value read from the file turns out not to fit the machine).
  std::string where() const;
  /// The same value with its path shown as "<path> (<label>)" in messages and in the paths of its
  /// entries, e.g. a list item by its name: "processes[0] (wbc).exe".
  Param labelled(std::string_view label) const;
  /// The same value placed at its key (for an entry of a mapping): fail() and where() then name the
  /// key's position, for a problem with the key itself (a bad name, a reserved name).
  Param keyPlace() const;

  // ---- mappings ----
  /// The entry `key` of this mapping; an error "missing required key" if there is none.
  Param at(std::string_view key) const;
  /// The entry `key` of this mapping, or an absent Param (also inside an absent optional section).
  Param find(std::string_view key) const;
  /// This must be a mapping with no other keys than `keys` (a typo would leave a default in force).
  void allowOnly(std::initializer_list<std::string_view> keys) const;
  void allowOnly(const std::vector<std::string>& keys) const;
  /// This must be a mapping.
  void requireMap() const;
  /// The entries of this mapping in file order.
  std::vector<std::pair<std::string, Param>> entries() const;

  // ---- lists ----
  /// This must be a list; its items (paths "key[i]").
  std::vector<Param> items() const;

  // ---- scalars (errors name this value) ----
  /// A finite number in `range` (as written), converted by `unit`.
  double number(Range range = {}, Unit unit = {}) const;
  /// number(), or `fallback` (already in the code's unit) when absent.
  double numberOr(double fallback, Range range = {}, Unit unit = {}) const;
  /// A number, or the keyword `word` (nullopt).
  std::optional<double> numberOrWord(std::string_view word, Range range = {}, Unit unit = {}) const;
  /// An integer in [lo, hi].
  long long integer(long long lo, long long hi) const;
  long long integerOr(long long fallback, long long lo, long long hi) const;
  bool boolean() const;
  bool booleanOr(bool fallback) const;
  /// Any scalar as text (may be empty).
  std::string text() const;
  std::string nonEmptyText() const;
  /// One of a fixed list of names.
  template <class E>
  E choice(std::initializer_list<std::pair<std::string_view, E>> options) const {
    std::vector<std::string_view> names;
    for (const auto& o : options) names.push_back(o.first);
    return (options.begin() + static_cast<std::ptrdiff_t>(choiceIndex(names)))->second;
  }
  /// The index in `names` of this scalar.
  std::size_t choiceIndex(const std::vector<std::string_view>& names) const;
  /// A list of exactly N numbers, each in `range` (as written), converted by `unit`.
  template <std::size_t N>
  std::array<double, N> numbers(Range range = {}, Unit unit = {}) const {
    const std::vector<double> v = numberList(N, range, unit);
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = v[i];
    return out;
  }
  std::vector<double> numberList(std::size_t n, Range range = {}, Unit unit = {}) const;

  /// Throws ConfigError naming this value's file, key path and line (for an absent key: the mapping's).
  [[noreturn]] void fail(const std::string& problem) const;

 private:
  friend Param loadParams(const std::string&, std::string_view, MessageStyle);
  friend Param parseParams(const std::string&, const std::string&, MessageStyle);
  Param(std::shared_ptr<const detail::ParamDocument> doc, const detail::ParamNode* node,
        const detail::ParamNode* parent, std::string path);
  [[noreturn]] void failAt(const detail::ParamPosition& at, const std::string& problem) const;
  detail::ParamPosition position() const;
  [[noreturn]] void failRange(const std::string& written, const std::string& value, double v,
                              const Range& range, const Unit& unit, bool integral) const;
  double parseNumber(const Range& range, const Unit& unit) const;
  Param child(std::string path, const detail::ParamNode* node) const;

  std::shared_ptr<const detail::ParamDocument> doc_;
  const detail::ParamNode* node_ = nullptr;
  const detail::ParamNode* parent_ = nullptr;  // for the location of an absent key
  std::string path_;
  bool at_key_ = false;  // keyPlace()
};

/// Reads the file `path` (following `base:`); the root must be a mapping. `what` names the file in the
/// error for an unreadable file: "<path>: cannot open <what>" ("cannot read" in MessageStyle::kProfile).
Param loadParams(const std::string& path, std::string_view what,
                 MessageStyle style = MessageStyle::kStandard);
/// Same from text; `source_name` stands for the path in messages, and a `base:` is looked for relative to
/// its directory.
Param parseParams(const std::string& text, const std::string& source_name,
                  MessageStyle style = MessageStyle::kStandard);

/// The one way a configuration type is read: `Config` says what its file is
/// (`static constexpr const char* kFileKind`, for messages) and builds itself from the parsed root
/// (`static Config fromParams(const Param& root)`, validating every key). Reads and validates the file
/// `path`; throws ConfigError "<path>: <key> (line N): <problem>". Start-up only.
template <class Config>
Config loadConfig(const std::string& path) {
  return Config::fromParams(loadParams(path, Config::kFileKind));
}
/// Same, from YAML text; `source_name` stands in for the path in messages.
template <class Config>
Config parseConfig(const std::string& yaml_text, const std::string& source_name = "<string>") {
  return Config::fromParams(parseParams(yaml_text, source_name));
}

}  // namespace toro::core
