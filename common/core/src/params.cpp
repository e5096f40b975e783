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

// The document as read, independent of yaml-cpp, so that `base:` files can be merged while every value
// keeps the file and line it was written at.
struct ParamNode {
  enum class Kind { kNull, kScalar, kList, kMap };
  Kind kind = Kind::kNull;
  std::string text;  // scalars
  int file = 0;      // index into ParamDocument::files
  int line = 0;      // 1-based, 0 unknown
  std::vector<ParamNode> items;
  std::vector<ParamEntry> entries;  // file order
};

struct ParamEntry {
  std::string key;
  int key_file = 0;
  int key_line = 0;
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
using Kind = ParamNode::Kind;

std::string location(const ParamDocument& doc, int file, const std::string& path, int line,
                     const std::string& problem) {
  std::ostringstream os;
  os << doc.files.at(static_cast<std::size_t>(file)) << ": " << (path.empty() ? "<top level>" : path);
  if (doc.style == MessageStyle::kBusFile) {
    os << ": " << problem;
    if (line > 0) os << " (line " << line << ")";
  } else {
    if (line > 0) os << " (line " << line << ")";
    os << ": " << problem;
  }
  return os.str();
}

[[noreturn]] void fail(const ParamDocument& doc, int file, const std::string& path, int line,
                       const std::string& problem) {
  throw ConfigError(location(doc, file, path, line, problem));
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
  out.file = file;
  out.line = n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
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
        const int key_line = kv.first.Mark().line >= 0 ? kv.first.Mark().line + 1 : 0;
        if (!kv.first.IsScalar()) fail(doc, file, path, key_line, "a key must be a plain name");
        const std::string key = kv.first.Scalar();
        for (const ParamEntry& e : out.entries) {
          if (e.key == key)
            fail(doc, file, join(path, key), key_line,
                 "duplicate key (first given at line " + std::to_string(e.key_line) + ")");
        }
        out.entries.push_back({key, file, key_line, convert(kv.second, file, doc, join(path, key))});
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
    const std::string& name = doc.files.at(static_cast<std::size_t>(file));
    if (doc.style == MessageStyle::kBusFile) throw ConfigError(name + ": <yaml>: parse error: " + e.what());
    throw ConfigError(name + ": YAML syntax error (line " + std::to_string(e.mark.line + 1) + "): " + e.msg);
  }
  ParamNode n = convert(root, file, doc, "");
  if (n.kind == Kind::kNull) fail(doc, file, "", 0, "file is empty");
  if (n.kind != Kind::kMap)
    fail(doc, file, "", n.line,
         doc.style == MessageStyle::kBusFile ? "must be a mapping" : "expected a mapping");
  return n;
}

std::string readFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open " + what);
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
      it->key_file = e.key_file;
      it->key_line = e.key_line;
      mergeInto(it->value, std::move(e.value));
    }
  }
  base.file = child.file;
  base.line = child.line;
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
  const std::string& including = doc.files.at(static_cast<std::size_t>(file));
  if (entry.value.kind != Kind::kScalar || entry.value.text.empty())
    fail(doc, file, "base", entry.value.line, "expected a file name");
  fs::path base = entry.value.text;
  if (base.is_relative()) base = fs::path(including).parent_path() / base;
  const std::string base_path = base.lexically_normal().string();
  const std::string id = identity(base_path);
  if (std::find(chain.begin(), chain.end(), id) != chain.end()) {
    std::string cycle;
    for (const auto& c : chain) cycle += c + " -> ";
    fail(doc, file, "base", entry.value.line, "base files form a cycle: " + cycle + id);
  }
  std::string text;
  try {
    text = readFile(base_path, "base file");
  } catch (const ConfigError&) {
    fail(doc, file, "base", entry.value.line, "cannot open the base file " + base_path);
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

const std::string& Param::file() const {
  const ParamNode* n = node_ ? node_ : parent_;
  return doc_->files.at(static_cast<std::size_t>(n ? n->file : 0));
}

int Param::line() const {
  const ParamNode* n = node_ ? node_ : parent_;
  return n ? n->line : 0;
}

void Param::failAt(int file, int line, const std::string& problem) const {
  core::fail(*doc_, file, path_, line, problem);
}

void Param::fail(const std::string& problem) const {
  const ParamNode* n = node_ ? node_ : parent_;
  failAt(n ? n->file : 0, n ? n->line : 0, problem);
}

void Param::requireMap() const {
  if (!isMap()) fail(doc_->style == MessageStyle::kBusFile ? "must be a mapping" : "expected a mapping");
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
  if (!p) {
    p.fail(doc_->style == MessageStyle::kBusFile ? "missing required key" : "required: missing required key");
  }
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
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    Param(doc_, &e.value, node_, join(path_, e.key))
        .failAt(e.key_file, e.key_line, "unknown key (allowed: " + list + ")");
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
  if (doc_->style == MessageStyle::kBusFile) fail(value + " is out of range " + interval);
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
  const bool bus = doc_->style == MessageStyle::kBusFile;
  if (!node_ || node_->kind != Kind::kScalar) {
    if (!node_) fail(bus ? "missing required key" : "required: missing required key");
    fail(bus ? "'<non-scalar>' is not a number" : "expected a number");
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
  const bool bus = doc_->style == MessageStyle::kBusFile;
  if (!node_) fail(bus ? "missing required key" : "required: missing required key");
  if (node_->kind != Kind::kScalar) fail(bus ? "'<non-scalar>' is not an integer" : "expected an integer");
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
  if (!node_)
    fail(doc_->style == MessageStyle::kBusFile ? "missing required key" : "required: missing required key");
  if (node_->kind != Kind::kScalar)
    fail(doc_->style == MessageStyle::kBusFile ? "must be a string" : "expected a string");
  return node_->text;
}

std::string Param::nonEmptyText() const {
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
  if (!node_)
    fail(doc_->style == MessageStyle::kBusFile ? "missing required key" : "required: missing required key");
  if (doc_->style == MessageStyle::kBusFile) fail("'" + t + "' is not one of " + listText(names, "", ", "));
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
  return parseParams(readFile(path, std::string(what)), path, style);
}

}  // namespace toro::core
