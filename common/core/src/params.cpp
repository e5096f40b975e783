#include "toro/core/params.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace toro::core {
namespace detail {

struct ParamEntry;

// Where a value (or a key) was written: file index, 1-based line and column (0: unknown).
struct ParamPosition {
  int file = 0;
  int line = 0;
  int column = 0;
};

// The document as read, independent of yaml-cpp, so that `base:` files can be merged while every value
// keeps the file and position it was written at.
struct ParamNode {
  enum class Kind { kNull, kScalar, kList, kMap };
  Kind kind = Kind::kNull;
  std::string text;  // scalars
  ParamPosition at;  // at.file: index into ParamDocument::files
  std::vector<ParamNode> items;
  std::vector<ParamEntry> entries;  // file order
};

struct ParamEntry {
  std::string key;
  ParamPosition key_at;
  ParamNode value;
};

struct ParamDocument {
  std::vector<std::string> files;  // [0]: the file loaded (or the source name)
  MessageStyle style = MessageStyle::kStandard;
  ParamNode root;
};

}  // namespace detail

namespace {

namespace fs = std::filesystem;
using detail::ParamDocument;
using detail::ParamEntry;
using detail::ParamNode;
using detail::ParamPosition;
using Kind = ParamNode::Kind;

bool profileStyle(const ParamDocument& doc) {
  return doc.style == MessageStyle::kProfile;
}

const std::string& fileName(const ParamDocument& doc, int file) {
  return doc.files.at(static_cast<std::size_t>(file));
}

// "<file>: <key> (line N)", or "<file>:<line>:<column>: <key>" for a profile.
std::string place(const ParamDocument& doc, const ParamPosition& at, const std::string& path) {
  const std::string key = !path.empty() ? path : profileStyle(doc) ? "(top level)" : "<top level>";
  std::string w = fileName(doc, at.file);
  if (profileStyle(doc)) {
    if (at.line > 0) w += ":" + std::to_string(at.line) + ":" + std::to_string(at.column);
    return w + ": " + key;
  }
  w += ": " + key;
  if (at.line > 0 && doc.style != MessageStyle::kBusFile) w += " (line " + std::to_string(at.line) + ")";
  return w;
}

[[noreturn]] void fail(const ParamDocument& doc, const ParamPosition& at, const std::string& path,
                       const std::string& problem) {
  std::string m = place(doc, at, path) + ": " + problem;
  if (doc.style == MessageStyle::kBusFile && at.line > 0) m += " (line " + std::to_string(at.line) + ")";
  throw ConfigError(m);
}

// The words that differ between the styles.
const char* missingKey(const ParamDocument& doc) {
  return doc.style == MessageStyle::kStandard ? "required: missing required key" : "missing required key";
}
const char* notAMapping(const ParamDocument& doc) {
  return doc.style == MessageStyle::kBusFile ? "must be a mapping" : "expected a mapping";
}
// text(), integer() or choice() of a list or mapping.
const char* notAScalar(const ParamDocument& doc, const char* standard, const char* bus) {
  return profileStyle(doc)                     ? "expected a single value (string or number)"
         : doc.style == MessageStyle::kBusFile ? bus
                                               : standard;
}

ParamPosition positionOf(const YAML::Node& n, int file) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? ParamPosition{file, m.line + 1, m.column + 1} : ParamPosition{file, 0, 0};
}

std::string join(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string unitText(const Unit& u) {
  return u.name.empty() ? std::string() : " [" + std::string(u.name) + "]";
}

std::string listText(const std::vector<std::string_view>& names, const char* quote, const char* last_sep) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) s += i + 1 == names.size() ? last_sep : ", ";
    s += quote + std::string(names[i]) + quote;
  }
  return s;
}

// ---- yaml-cpp -> ParamNode ----

ParamNode convert(const YAML::Node& n, int file, ParamDocument& doc, const std::string& path) {
  ParamNode out;
  out.at = positionOf(n, file);
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      out.kind = Kind::kScalar;
      out.text = n.Scalar();
      break;
    case YAML::NodeType::Sequence:
      out.kind = Kind::kList;
      for (std::size_t i = 0; i < n.size(); ++i)
        out.items.push_back(convert(n[i], file, doc, path + "[" + std::to_string(i) + "]"));
      break;
    case YAML::NodeType::Map:
      out.kind = Kind::kMap;
      for (const auto& kv : n) {
        const ParamPosition key_at = positionOf(kv.first, file);
        if (!kv.first.IsScalar()) fail(doc, key_at, path, "a key must be a plain name");
        const std::string key = kv.first.Scalar();
        for (const ParamEntry& e : out.entries) {
          if (e.key == key)
            fail(doc, key_at, join(path, key),
                 profileStyle(doc)
                     ? std::string("key given twice")
                     : "duplicate key (first given at line " + std::to_string(e.key_at.line) + ")");
        }
        out.entries.push_back({key, key_at, convert(kv.second, file, doc, join(path, key))});
      }
      break;
    default:
      out.kind = Kind::kNull;
  }
  return out;
}

ParamNode parseText(const std::string& text, int file, ParamDocument& doc) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    const std::string& name = fileName(doc, file);
    if (doc.style == MessageStyle::kBusFile) throw ConfigError(name + ": <yaml>: parse error: " + e.what());
    if (profileStyle(doc)) {
      throw ConfigError(name + ":" + std::to_string(e.mark.line + 1) + ":" +
                        std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
    }
    throw ConfigError(name + ": YAML syntax error (line " + std::to_string(e.mark.line + 1) + "): " + e.msg);
  }
  ParamNode n = convert(root, file, doc, "");
  if (profileStyle(doc) && n.kind != Kind::kMap)
    fail(doc, n.at, "", "a profile is a mapping with keys version, variables, processes, ...");
  if (n.kind == Kind::kNull) fail(doc, {file, 0, 0}, "", "file is empty");
  if (n.kind != Kind::kMap) fail(doc, n.at, "", notAMapping(doc));
  return n;
}

std::string readFile(const std::string& path, const std::string& what, MessageStyle style) {
  std::ifstream in(path);
  if (!in)
    throw ConfigError(path + (style == MessageStyle::kProfile ? ": cannot read " : ": cannot open ") + what);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ConfigError(path + ": read error");
  return ss.str();
}

// `child` on top of `base`: mappings key by key (recursively), anything else replaced.
void mergeInto(ParamNode& base, ParamNode&& child) {
  if (base.kind != Kind::kMap || child.kind != Kind::kMap) {
    base = std::move(child);
    return;
  }
  for (ParamEntry& e : child.entries) {
    auto it = std::find_if(base.entries.begin(), base.entries.end(),
                           [&](const ParamEntry& b) { return b.key == e.key; });
    if (it == base.entries.end()) {
      base.entries.push_back(std::move(e));
    } else {
      it->key_at = e.key_at;
      mergeInto(it->value, std::move(e.value));
    }
  }
  base.at = child.at;
}

std::string identity(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? fs::path(path).lexically_normal().string() : p.string();
}

// Replaces a top-level `base:` of `node` (read from doc.files[file]) by the base file's content with the
// node's keys on top. `chain`: the files being resolved, for cycle detection.
void resolveBase(ParamNode& node, int file, ParamDocument& doc, std::vector<std::string>& chain) {
  auto it = std::find_if(node.entries.begin(), node.entries.end(),
                         [](const ParamEntry& e) { return e.key == "base"; });
  if (it == node.entries.end()) return;
  const ParamEntry entry = *it;
  node.entries.erase(it);
  const std::string& including = fileName(doc, file);
  if (entry.value.kind != Kind::kScalar || entry.value.text.empty())
    fail(doc, entry.value.at, "base", "expected a file name");
  fs::path base = entry.value.text;
  if (base.is_relative()) base = fs::path(including).parent_path() / base;
  const std::string base_path = base.lexically_normal().string();
  const std::string id = identity(base_path);
  if (std::find(chain.begin(), chain.end(), id) != chain.end()) {
    std::string cycle;
    for (const auto& c : chain) cycle += c + " -> ";
    fail(doc, entry.value.at, "base", "base files form a cycle: " + cycle + id);
  }
  std::string text;
  try {
    text = readFile(base_path, "base file", doc.style);
  } catch (const ConfigError&) {
    fail(doc, entry.value.at, "base", "cannot open the base file " + base_path);
  }
  doc.files.push_back(base_path);
  const int base_file = static_cast<int>(doc.files.size()) - 1;
  ParamNode merged = parseText(text, base_file, doc);
  chain.push_back(id);
  resolveBase(merged, base_file, doc, chain);
  chain.pop_back();
  mergeInto(merged, std::move(node));
  node = std::move(merged);
}

}  // namespace

// ---- Param ----

Param::Param(std::shared_ptr<const ParamDocument> doc, const ParamNode* node, const ParamNode* parent,
             std::string path)
    : doc_(std::move(doc)), node_(node), parent_(parent), path_(std::move(path)) {}

Param Param::child(std::string path, const ParamNode* node) const {
  return Param(doc_, node, node_, std::move(path));
}

bool Param::isNull() const {
  return node_ && node_->kind == Kind::kNull;
}
bool Param::isMap() const {
  return node_ && node_->kind == Kind::kMap;
}
bool Param::isList() const {
  return node_ && node_->kind == Kind::kList;
}

ParamPosition Param::position() const {
  if (at_key_ && node_ && parent_ && parent_->kind == Kind::kMap) {
    for (const ParamEntry& e : parent_->entries) {
      if (&e.value == node_) return e.key_at;
    }
  }
  const ParamNode* n = node_ ? node_ : parent_;  // an absent key: its mapping's position
  return n ? n->at : ParamPosition{};
}

const std::string& Param::file() const {
  return fileName(*doc_, position().file);
}

int Param::line() const {
  return position().line;
}

int Param::column() const {
  return position().column;
}

std::string Param::where() const {
  return place(*doc_, position(), path_);
}

Param Param::labelled(std::string_view label) const {
  Param p = *this;
  p.path_ += " (" + std::string(label) + ")";
  return p;
}

Param Param::keyPlace() const {
  Param p = *this;
  p.at_key_ = true;
  return p;
}

void Param::failAt(const ParamPosition& at, const std::string& problem) const {
  core::fail(*doc_, at, path_, problem);
}

void Param::fail(const std::string& problem) const {
  failAt(position(), problem);
}

void Param::requireMap() const {
  if (!isMap()) fail(notAMapping(*doc_));
}

Param Param::find(std::string_view key) const {
  if (!node_) return Param(doc_, nullptr, parent_, join(path_, key));  // in an absent optional section
  requireMap();
  for (const ParamEntry& e : node_->entries) {
    if (e.key == key) return child(join(path_, key), &e.value);
  }
  return child(join(path_, key), nullptr);
}

Param Param::at(std::string_view key) const {
  Param p = find(key);
  if (!p && profileStyle(*doc_) && node_) fail("missing required key '" + std::string(key) + "'");
  if (!p) p.fail(missingKey(*doc_));
  return p;
}

void Param::allowOnly(std::initializer_list<std::string_view> keys) const {
  allowOnly(std::vector<std::string>(keys.begin(), keys.end()));
}

void Param::allowOnly(const std::vector<std::string>& keys) const {
  requireMap();
  const std::set<std::string> allowed(keys.begin(), keys.end());
  for (const ParamEntry& e : node_->entries) {
    if (allowed.count(e.key)) continue;
    // A profile lists the keys in schema order, the other files alphabetically.
    std::string list;
    if (profileStyle(*doc_)) {
      for (const auto& a : keys) {
        if (!list.empty()) list += ", ";
        list += a;
      }
    } else {
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    }
    const std::string unknown = profileStyle(*doc_) ? "unknown key '" + e.key + "'" : "unknown key";
    child(join(path_, e.key), &e.value).failAt(e.key_at, unknown + " (allowed: " + list + ")");
  }
}

std::vector<std::pair<std::string, Param>> Param::entries() const {
  requireMap();
  std::vector<std::pair<std::string, Param>> out;
  for (const ParamEntry& e : node_->entries) out.emplace_back(e.key, child(join(path_, e.key), &e.value));
  return out;
}

std::vector<Param> Param::items() const {
  if (!isList()) fail(doc_->style == MessageStyle::kBusFile ? "must be a list" : "expected a list");
  std::vector<Param> out;
  for (std::size_t i = 0; i < node_->items.size(); ++i)
    out.push_back(child(path_ + "[" + std::to_string(i) + "]", &node_->items[i]));
  return out;
}

void Param::failRange(const std::string& written, const std::string& value, double v, const Range& r,
                      const Unit& u, bool integral) const {
  auto num = [&](double x) {
    if (integral) return std::to_string(static_cast<long long>(x));
    std::ostringstream os;
    os << x;
    return os.str();
  };
  const std::string interval = std::string(r.lo_open ? "(" : "[") + num(r.lo) + ", " + num(r.hi) + "]";
  if (doc_->style != MessageStyle::kStandard) fail(value + " is out of range " + interval);
  const bool below = r.lo_open ? !(v > r.lo) : !(v >= r.lo);
  const bool two_sided = std::isfinite(r.lo) && std::isfinite(r.hi);
  std::string m;
  // A half-open or one-sided range is easily misread: the violated bound comes first.
  if (!two_sided || r.lo_open) {
    m = below ? std::string("must be ") + (r.lo_open ? "> " : ">= ") + num(r.lo) : "must be <= " + num(r.hi);
    if (two_sided) m += "; ";
  }
  if (two_sided) m += "must be in " + interval;
  fail(m + unitText(u) + " (got " + written + ")");
}

double Param::parseNumber(const Range& range, const Unit& unit) const {
  const bool bus = doc_->style != MessageStyle::kStandard;  // a profile words numbers as the bus file
  if (!node_ || node_->kind != Kind::kScalar) {
    if (!node_) fail(missingKey(*doc_));
    fail(notAScalar(*doc_, "expected a number", "'<non-scalar>' is not a number"));
  }
  double v = 0;
  if (!YAML::convert<double>::decode(YAML::Node(node_->text), v)) {
    fail(bus ? "'" + node_->text + "' is not a number" : "expected a number, got '" + node_->text + "'");
  }
  if (!std::isfinite(v))
    fail(bus ? std::string("must be finite") : "must be finite (got " + node_->text + ")");
  if (!range.contains(v)) {
    std::ostringstream os;
    os << v;
    failRange(node_->text, os.str(), v, range, unit, false);
  }
  return v;
}

double Param::number(Range range, Unit unit) const {
  const double v = parseNumber(range, unit);
  return unit.to_internal == 1.0 ? v : v * unit.to_internal;
}

double Param::numberOr(double fallback, Range range, Unit unit) const {
  return present() ? number(range, unit) : fallback;
}

std::optional<double> Param::numberOrWord(std::string_view word, Range range, Unit unit) const {
  if (node_ && node_->kind == Kind::kScalar && node_->text == word) return std::nullopt;
  const std::string expected = "expected a number or '" + std::string(word) + "'";
  if (!node_ || node_->kind != Kind::kScalar) fail(expected);
  double v = 0;
  if (!YAML::convert<double>::decode(YAML::Node(node_->text), v))
    fail(expected + ", got '" + node_->text + "'");
  return number(range, unit);
}

long long Param::integer(long long lo, long long hi) const {
  const bool bus = doc_->style != MessageStyle::kStandard;  // a profile words integers as the bus file
  if (!node_) fail(missingKey(*doc_));
  if (node_->kind != Kind::kScalar)
    fail(notAScalar(*doc_, "expected an integer", "'<non-scalar>' is not an integer"));
  long long v = 0;
  if (!YAML::convert<long long>::decode(YAML::Node(node_->text), v)) {
    fail(bus ? "'" + node_->text + "' is not an integer" : "expected an integer, got '" + node_->text + "'");
  }
  if (v < lo || v > hi) {
    failRange(node_->text, std::to_string(v), static_cast<double>(v),
              Range::closed(static_cast<double>(lo), static_cast<double>(hi)), Unit{}, true);
  }
  return v;
}

long long Param::integerOr(long long fallback, long long lo, long long hi) const {
  return present() ? integer(lo, hi) : fallback;
}

bool Param::boolean() const {
  if (!node_) fail("required: missing required key");
  bool b = false;
  if (node_->kind != Kind::kScalar) fail("expected true or false");
  if (!YAML::convert<bool>::decode(YAML::Node(node_->text), b))
    fail("expected true or false, got '" + node_->text + "'");
  return b;
}

bool Param::booleanOr(bool fallback) const {
  return present() ? boolean() : fallback;
}

std::string Param::text() const {
  if (!node_) fail(missingKey(*doc_));
  if (node_->kind != Kind::kScalar) fail(notAScalar(*doc_, "expected a string", "must be a string"));
  return node_->text;
}

std::string Param::nonEmptyText() const {
  if (profileStyle(*doc_) && node_ && node_->kind == Kind::kScalar && node_->text.empty())
    fail("must not be empty");
  if (profileStyle(*doc_)) return text();
  const bool bus = doc_->style == MessageStyle::kBusFile;
  if (node_ && (node_->kind != Kind::kScalar || node_->text.empty()))
    fail(bus ? (node_->kind != Kind::kScalar ? "must be a string" : "must not be empty")
             : "expected a non-empty string");
  return text();
}

std::size_t Param::choiceIndex(const std::vector<std::string_view>& names) const {
  const std::string t = node_ && node_->kind == Kind::kScalar ? node_->text : std::string();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (node_ && node_->kind == Kind::kScalar && names[i] == t) return i;
  }
  if (!node_) fail(missingKey(*doc_));
  if (doc_->style == MessageStyle::kBusFile) fail("'" + t + "' is not one of " + listText(names, "", ", "));
  if (profileStyle(*doc_)) {
    if (node_->kind != Kind::kScalar) fail(notAScalar(*doc_, "", ""));
    std::string expected;
    for (const auto& n : names) {
      if (!expected.empty()) expected += '|';
      expected += n;
    }
    fail("invalid value '" + t + "' (expected " + expected + ")");
  }
  const std::string got = node_->kind == Kind::kScalar ? " (got '" + t + "')" : "";
  if (names.size() <= 3) fail("expected " + listText(names, "'", " or ") + got);
  fail("expected one of " + listText(names, "'", ", ") + got);
}

std::vector<double> Param::numberList(std::size_t n, Range range, Unit unit) const {
  if (!node_) fail("required: missing required key");
  if (!isList() || node_->items.size() != n)
    fail("expected a list of " + std::to_string(n) + " numbers" + unitText(unit));
  std::vector<double> out;
  for (const Param& p : items()) out.push_back(p.number(range, unit));
  return out;
}

// ---- documents ----

Param parseParams(const std::string& text, const std::string& source_name, MessageStyle style) {
  auto doc = std::make_shared<ParamDocument>();
  doc->style = style;
  doc->files.push_back(source_name);
  doc->root = parseText(text, 0, *doc);
  std::vector<std::string> chain{identity(source_name)};
  resolveBase(doc->root, 0, *doc, chain);
  return Param(doc, &doc->root, nullptr, "");
}

Param loadParams(const std::string& path, std::string_view what, MessageStyle style) {
  return parseParams(readFile(path, std::string(what), style), path, style);
}

}  // namespace toro::core
