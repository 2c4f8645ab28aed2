#pragma once
// A YAML node that knows its file, position and key path, so that every config error can say
// `config/rig.yaml:14:7: plant.motors[1].tau: must be > 0, got -1.7`.

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rigmpc {

/// Bad user input in a config, scenario or log file. The message names file, line, column, field.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class YamlNode {
 public:
  /// Loads a whole file; throws ConfigError for a missing path, a directory, anything but a regular
  /// file, a file larger than kMaxInputFileBytes (1 MiB, model/hard_limits.hpp), a YAML syntax
  /// error and a key that appears twice in one map.
  static YamlNode LoadFile(const std::string& path);
  /// Parses text as if it were the file `name` (tests and fuzzers), with the same checks.
  static YamlNode LoadString(const std::string& text, const std::string& name);

  /// The required child `key` of a map; a missing key is an error at this node.
  YamlNode operator[](const std::string& key) const;
  std::optional<YamlNode> Optional(const std::string& key) const;
  bool Has(const std::string& key) const;
  /// Every key of this map must be one of `allowed`; the first other key is an error at that key.
  void CheckKeys(std::initializer_list<const char*> allowed) const;
  /// The elements of a sequence (an error if this is not a sequence).
  std::vector<YamlNode> Items() const;
  /// The keys of a map, in file order.
  std::vector<std::string> Keys() const;

  double AsDouble() const;          // finite number
  long AsInt() const;
  bool AsBool() const;
  std::string AsString() const;
  std::vector<double> AsDoubles() const;

  bool IsMap() const { return node_.IsMap(); }
  bool IsSequence() const { return node_.IsSequence(); }
  bool IsScalar() const { return node_.IsScalar(); }

  /// A command-line override: replaces (or adds) the value at a dotted key path such as
  /// "mpc.horizon" or "plant.motors[1].tau" with the YAML text `value` ("50", "[0.002, 0.4]").
  /// Every map and sequence on the way must exist; the parsers that read the tree afterwards
  /// reject unknown keys and bad values as they do for the file, and their errors at or under the
  /// overridden key name the override ("--set mpc.horizon=-3: mpc.horizon: ...") instead of a place
  /// in the file. A malformed path (an empty key, a bad or huge index) is an error naming it.
  void Override(const std::string& dotted_path, const std::string& value);

  /// Throws ConfigError "file:line:col: path: message" at this node, or "--set KEY=VALUE: path:
  /// message" for a node an override put there.
  [[noreturn]] void Fail(const std::string& message) const;
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  int line() const { return node_.Mark().line + 1; }
  int column() const { return node_.Mark().column + 1; }

  struct AppliedOverride {
    std::string path;   // canonical key path, as path() spells it
    std::string text;   // "KEY=VALUE" as given
  };

 private:
  YamlNode(YAML::Node node, std::string file, std::string path,
           std::shared_ptr<std::vector<AppliedOverride>> overrides)
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)), overrides_(std::move(overrides)) {}
  YamlNode Child(YAML::Node node, std::string path) const { return YamlNode(std::move(node), file_, std::move(path), overrides_); }
  std::string ChildPath(const std::string& key) const;
  /// The override that put this node (or one above it) there, if any.
  const AppliedOverride* OverrideOf() const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::shared_ptr<std::vector<AppliedOverride>> overrides_;   // shared by every node of one document
};

/// ReadPositive's bounds: a positive setting outside them is a typo, and its square (variances,
/// weights) would underflow or overflow the solvers' arithmetic.
inline constexpr double kSmallestPositiveSetting = 1e-9;
inline constexpr double kLargestPositiveSetting = 1e9;

// Checked reads: each names the field and the offending value on failure.
/// In [kSmallestPositiveSetting, kLargestPositiveSetting].
double ReadPositive(const YamlNode& map, const std::string& key);
/// In [0, kLargestPositiveSetting].
double ReadNonNegative(const YamlNode& map, const std::string& key);
double ReadInRange(const YamlNode& map, const std::string& key, double lo, double hi);
double ReadDouble(const YamlNode& map, const std::string& key);
/// An optional key with a default.
double ReadDouble(const YamlNode& map, const std::string& key, double fallback);
double ReadInRange(const YamlNode& map, const std::string& key, double lo, double hi, double fallback);

}  // namespace rigmpc
