#include "rigmpc/model/yaml_node.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include <sys/stat.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "rigmpc/model/hard_limits.hpp"

namespace rigmpc {
namespace {

std::string FormatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string TooLarge(const std::string& name, long long bytes) {
  return name + ": " + std::to_string(bytes) + " bytes, more than the " + std::to_string(kMaxInputFileBytes) +
         " bytes (1 MiB) a config or scenario file may have";
}

// The whole file, refused before it is read when it is not a regular file or too large.
std::string ReadInputFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw ConfigError(path + ": no such file");
  if (S_ISDIR(st.st_mode)) throw ConfigError(path + ": is a directory, expected a YAML file");
  if (!S_ISREG(st.st_mode)) throw ConfigError(path + ": not a regular file (a FIFO or a device?), expected a YAML file");
  if (st.st_size > kMaxInputFileBytes) throw ConfigError(TooLarge(path, st.st_size));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot be read");
  std::string text(static_cast<std::size_t>(kMaxInputFileBytes) + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > static_cast<std::size_t>(kMaxInputFileBytes)) throw ConfigError(TooLarge(path, st.st_size));  // it grew
  return text;
}

// Walks the parser's events (linear in the text: an alias is one event, never expanded) and throws
// at the second occurrence of a key in one map. yaml-cpp keeps both and its lookups find the first,
// so a repeated key would otherwise be silently ignored.
class DuplicateKeyCheck final : public YAML::EventHandler {
 public:
  explicit DuplicateKeyCheck(std::string name) : name_(std::move(name)) {}
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { Node(mark, "~"); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { Node(mark, nullptr); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t, const std::string& value) override {
    Node(mark, value.c_str());
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    Node(mark, nullptr);
    levels_.push_back(Level{false});
  }
  void OnSequenceEnd() override { levels_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    Node(mark, nullptr);
    levels_.push_back(Level{true});
  }
  void OnMapEnd() override { levels_.pop_back(); }

 private:
  struct Level {
    bool map;
    bool at_key{true};
    std::map<std::string, YAML::Mark> keys{};
  };
  // Every node starts with this; `scalar` is its text when it is a scalar (a possible key).
  void Node(const YAML::Mark& mark, const char* scalar) {
    if (levels_.empty() || !levels_.back().map) return;
    Level& level = levels_.back();
    if (level.at_key && scalar != nullptr) {
      const auto [it, inserted] = level.keys.emplace(scalar, mark);
      if (!inserted)
        throw ConfigError(name_ + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1) +
                          ": duplicate key '" + scalar + "' (first at line " + std::to_string(it->second.line + 1) +
                          "): each key may appear once in a map");
    }
    level.at_key = !level.at_key;
  }

  std::string name_;
  std::vector<Level> levels_;
};

YAML::Node Parse(const std::string& text, const std::string& name) {
  if (text.size() > static_cast<std::size_t>(kMaxInputFileBytes))
    throw ConfigError(TooLarge(name, static_cast<long long>(text.size())));
  try {
    std::istringstream events(text);
    YAML::Parser parser(events);
    DuplicateKeyCheck check(name);
    parser.HandleNextDocument(check);
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(name + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                      ": YAML syntax error: " + e.msg);
  }
}

// "a.b[1].c" -> "a", "b", "[1]", "c". Every key is non-empty; an index is digits in brackets.
std::vector<std::string> SplitKeyPath(const std::string& path, const std::string& what) {
  constexpr std::size_t kMaxIndexDigits = 6;
  const auto fail = [&](const std::string& message) { throw ConfigError(what + ": " + message); };
  std::vector<std::string> parts;
  std::size_t i = 0;
  const auto read_key = [&] {
    const std::size_t start = i;
    while (i < path.size() && path[i] != '.' && path[i] != '[' && path[i] != ']') ++i;
    if (i == start)
      fail(path.empty() ? std::string("empty key path")
                        : "empty key at character " + std::to_string(start + 1) + " of '" + path + "'");
    parts.push_back(path.substr(start, i - start));
  };
  read_key();
  while (i < path.size()) {
    if (path[i] == '.') {
      ++i;
      read_key();
    } else if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      const std::string bracket = path.substr(i, close == std::string::npos ? std::string::npos : close - i + 1);
      const std::string digits = bracket.size() >= 2 ? bracket.substr(1, bracket.size() - 2) : "";
      if (close == std::string::npos || digits.empty() ||
          digits.find_first_not_of("0123456789") != std::string::npos)
        fail("bad index '" + bracket + "' (expected [N])");
      if (digits.size() > kMaxIndexDigits) fail("index " + bracket + " is too large");
      parts.push_back(bracket);
      i = close + 1;
    } else {
      fail("unexpected ']' at character " + std::to_string(i + 1) + " of '" + path + "'");
    }
  }
  return parts;
}

std::string JoinKeyPath(const std::vector<std::string>& parts) {
  std::string path;
  for (const std::string& p : parts) path += p.front() == '[' || path.empty() ? p : "." + p;
  return path;
}

}  // namespace

YamlNode YamlNode::LoadFile(const std::string& path) {
  return YamlNode(Parse(ReadInputFile(path), path), path, "", std::make_shared<std::vector<AppliedOverride>>());
}

YamlNode YamlNode::LoadString(const std::string& text, const std::string& name) {
  return YamlNode(Parse(text, name), name, "", std::make_shared<std::vector<AppliedOverride>>());
}

std::string YamlNode::ChildPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

const YamlNode::AppliedOverride* YamlNode::OverrideOf() const {
  if (!overrides_) return nullptr;
  for (auto it = overrides_->rbegin(); it != overrides_->rend(); ++it) {  // the last one wins
    const std::string& p = it->path;
    if (path_ == p || (path_.size() > p.size() && path_.compare(0, p.size(), p) == 0 &&
                       (path_[p.size()] == '.' || path_[p.size()] == '[')))
      return &*it;
  }
  return nullptr;
}

void YamlNode::Fail(const std::string& message) const {
  std::ostringstream s;
  if (const AppliedOverride* o = OverrideOf()) {
    s << "--set " << o->text;
  } else {
    s << file_;
    // yaml-cpp marks a node it did not find at -1; keep the file name alone then.
    if (node_.Mark().line >= 0) s << ":" << line() << ":" << column();
  }
  s << ": " << (path_.empty() ? std::string("(top level)") : path_) << ": " << message;
  throw ConfigError(s.str());
}

void YamlNode::Override(const std::string& dotted_path, const std::string& value) {
  const std::string what = "--set " + dotted_path + "=" + value;
  const std::vector<std::string> parts = SplitKeyPath(dotted_path, what);
  const auto fail = [&](const YamlNode& at, const std::string& message) {
    throw ConfigError(what + ": " + message + " (in " + (at.path_.empty() ? std::string("the top level") : at.path_) +
                      " of " + file_ + ")");
  };
  YAML::Node replacement;
  try {
    replacement = YAML::Load(value);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(what + ": YAML syntax error: " + e.msg);
  }
  // YAML::Node's assignment writes through to the tree, so the walk re-seats an optional instead.
  std::optional<YamlNode> at(*this);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    const std::string& part = parts[i];
    if (part.front() == '[') {
      const std::size_t index = std::stoul(part.substr(1, part.size() - 2));  // at most 6 digits
      if (!at->node_.IsSequence()) fail(*at, "expected a list before " + part);
      if (index >= at->node_.size())
        fail(*at, "no element " + std::to_string(index) + " (it has " + std::to_string(at->node_.size()) + ")");
      at.emplace(at->Child(at->node_[index], at->path_ + part));
    } else {
      if (at->node_.IsSequence())
        fail(*at, "a list has no key '" + part + "': index it as [" +
                      (part.find_first_not_of("0123456789") == std::string::npos ? part : std::string("0")) + "]");
      if (!at->node_.IsMap()) fail(*at, "expected a map with key '" + part + "'");
      if (!at->Has(part)) fail(*at, "missing key '" + part + "'");
      at.emplace((*at)[part]);
    }
  }
  const std::string& last = parts.back();
  YAML::Node target = at->node_;
  if (last.front() == '[') {
    const std::size_t index = std::stoul(last.substr(1, last.size() - 2));
    if (!target.IsSequence() || index >= target.size()) fail(*at, "no element " + std::to_string(index));
    target[index] = replacement;
  } else {
    if (!target.IsMap()) fail(*at, "expected a map");
    target[last] = replacement;
  }
  overrides_->push_back({JoinKeyPath(parts), dotted_path + "=" + value});
}

bool YamlNode::Has(const std::string& key) const {
  if (!node_.IsMap()) return false;
  for (const auto& kv : node_)
    if (kv.first.IsScalar() && kv.first.Scalar() == key) return true;
  return false;
}

YamlNode YamlNode::operator[](const std::string& key) const {
  if (!node_.IsMap()) Fail("expected a map with key '" + key + "'");
  for (const auto& kv : node_)
    if (kv.first.IsScalar() && kv.first.Scalar() == key)
      return Child(kv.second, ChildPath(key));
  Fail("missing key '" + key + "'");
}

std::optional<YamlNode> YamlNode::Optional(const std::string& key) const {
  if (!Has(key)) return std::nullopt;
  return (*this)[key];
}

void YamlNode::CheckKeys(std::initializer_list<const char*> allowed) const {
  if (!node_.IsMap()) Fail("expected a map");
  for (const auto& kv : node_) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      Child(kv.first, ChildPath(key)).Fail("unknown key (expected one of: " + list + ")");
    }
  }
}

std::vector<YamlNode> YamlNode::Items() const {
  if (!node_.IsSequence()) Fail("expected a list");
  std::vector<YamlNode> items;
  for (std::size_t i = 0; i < node_.size(); ++i)
    items.push_back(Child(node_[i], path_ + "[" + std::to_string(i) + "]"));
  return items;
}

std::vector<std::string> YamlNode::Keys() const {
  if (!node_.IsMap()) Fail("expected a map");
  std::vector<std::string> keys;
  for (const auto& kv : node_) keys.push_back(kv.first.Scalar());
  return keys;
}

double YamlNode::AsDouble() const {
  if (!node_.IsScalar()) Fail("expected a number");
  double v = 0;
  if (!YAML::convert<double>::decode(node_, v)) Fail("expected a number, got '" + node_.Scalar() + "'");
  if (!std::isfinite(v)) Fail("must be finite, got " + node_.Scalar());
  return v;
}

long YamlNode::AsInt() const {
  if (!node_.IsScalar()) Fail("expected an integer");
  long v = 0;
  if (!YAML::convert<long>::decode(node_, v)) Fail("expected an integer, got '" + node_.Scalar() + "'");
  return v;
}

bool YamlNode::AsBool() const {
  bool v = false;
  if (!node_.IsScalar() || !YAML::convert<bool>::decode(node_, v))
    Fail("expected true or false, got '" + (node_.IsScalar() ? node_.Scalar() : std::string("?")) + "'");
  return v;
}

std::string YamlNode::AsString() const {
  if (!node_.IsScalar()) Fail("expected a string");
  return node_.Scalar();
}

std::vector<double> YamlNode::AsDoubles() const {
  std::vector<double> values;
  for (const auto& item : Items()) values.push_back(item.AsDouble());
  return values;
}

double ReadDouble(const YamlNode& map, const std::string& key) { return map[key].AsDouble(); }

double ReadDouble(const YamlNode& map, const std::string& key, double fallback) {
  const auto node = map.Optional(key);
  return node ? node->AsDouble() : fallback;
}

double ReadPositive(const YamlNode& map, const std::string& key) {
  const YamlNode node = map[key];
  const double v = node.AsDouble();
  if (!(v > 0)) node.Fail("must be > 0, got " + FormatNumber(v));
  if (v < kSmallestPositiveSetting || v > kLargestPositiveSetting)
    node.Fail("must be in [" + FormatNumber(kSmallestPositiveSetting) + ", " + FormatNumber(kLargestPositiveSetting) +
              "], got " + FormatNumber(v));
  return v;
}

double ReadNonNegative(const YamlNode& map, const std::string& key) {
  const YamlNode node = map[key];
  const double v = node.AsDouble();
  if (!(v >= 0)) node.Fail("must be >= 0, got " + FormatNumber(v));
  if (v > kLargestPositiveSetting)
    node.Fail("must be in [0, " + FormatNumber(kLargestPositiveSetting) + "], got " + FormatNumber(v));
  return v;
}

double ReadInRange(const YamlNode& map, const std::string& key, double lo, double hi) {
  const YamlNode node = map[key];
  const double v = node.AsDouble();
  if (v < lo || v > hi)
    node.Fail("must be in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "], got " + FormatNumber(v));
  return v;
}

double ReadInRange(const YamlNode& map, const std::string& key, double lo, double hi, double fallback) {
  return map.Has(key) ? ReadInRange(map, key, lo, hi) : fallback;
}

}  // namespace rigmpc
