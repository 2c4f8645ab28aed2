#include "rigmpc/model/yaml_node.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

namespace rigmpc {
namespace {

std::string FormatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

YamlNode YamlNode::LoadFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ConfigError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path + ": is a directory, expected a YAML file");
  try {
    return YamlNode(YAML::LoadFile(path), path, "");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot be read");
  }
}

YamlNode YamlNode::LoadString(const std::string& text, const std::string& name) {
  try {
    return YamlNode(YAML::Load(text), name, "");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(name + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  }
}

std::string YamlNode::ChildPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void YamlNode::Fail(const std::string& message) const {
  std::ostringstream s;
  s << file_;
  // yaml-cpp marks a node it did not find at -1; keep the file name alone then.
  if (node_.Mark().line >= 0) s << ":" << line() << ":" << column();
  s << ": " << (path_.empty() ? std::string("(top level)") : path_) << ": " << message;
  throw ConfigError(s.str());
}

void YamlNode::Override(const std::string& dotted_path, const std::string& value) {
  // Split "a.b[1].c" into the keys a, b, [1], c; an index is kept as "[1]".
  std::vector<std::string> parts;
  std::string cur;
  for (char ch : dotted_path) {
    if (ch == '.' || ch == '[') {
      if (!cur.empty()) parts.push_back(cur);
      cur = ch == '[' ? "[" : "";
    } else if (ch == ']') {
      parts.push_back(cur + "]");
      cur.clear();
    } else {
      cur += ch;
    }
  }
  if (!cur.empty()) parts.push_back(cur);
  if (parts.empty()) throw ConfigError(file_ + ": override: empty key path");
  const auto parse_index = [&](const std::string& part) -> std::size_t {
    const std::string digits = part.substr(1, part.size() - 2);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
      throw ConfigError("override " + dotted_path + ": bad index '" + part + "'");
    return std::stoul(digits);
  };
  YAML::Node replacement;
  try {
    replacement = YAML::Load(value);
  } catch (const YAML::ParserException& e) {
    throw ConfigError("override " + dotted_path + "=" + value + ": YAML syntax error: " + e.msg);
  }
  // YAML::Node's assignment writes through to the tree, so the walk re-seats an optional instead.
  std::optional<YamlNode> at(*this);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    const std::string& part = parts[i];
    if (part.front() == '[') {
      const std::size_t index = parse_index(part);
      const std::vector<YamlNode> items = at->Items();
      if (index >= items.size())
        at->Fail("override " + dotted_path + ": no element " + std::to_string(index) + " (it has " +
                 std::to_string(items.size()) + ")");
      at.emplace(items[index]);
    } else {
      at.emplace((*at)[part]);
    }
  }
  const std::string& last = parts.back();
  YAML::Node target = at->node_;
  if (last.front() == '[') {
    const std::size_t index = parse_index(last);
    if (!target.IsSequence() || index >= target.size())
      at->Fail("override " + dotted_path + ": no element " + std::to_string(index));
    target[index] = replacement;
  } else {
    if (!target.IsMap()) at->Fail("override " + dotted_path + ": expected a map");
    target[last] = replacement;
  }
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
      return YamlNode(kv.second, file_, ChildPath(key));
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
      YamlNode(kv.first, file_, ChildPath(key)).Fail("unknown key (expected one of: " + list + ")");
    }
  }
}

std::vector<YamlNode> YamlNode::Items() const {
  if (!node_.IsSequence()) Fail("expected a list");
  std::vector<YamlNode> items;
  for (std::size_t i = 0; i < node_.size(); ++i)
    items.push_back(YamlNode(node_[i], file_, path_ + "[" + std::to_string(i) + "]"));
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
  return v;
}

double ReadNonNegative(const YamlNode& map, const std::string& key) {
  const YamlNode node = map[key];
  const double v = node.AsDouble();
  if (!(v >= 0)) node.Fail("must be >= 0, got " + FormatNumber(v));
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
