#pragma once
// The shipped config/rig.yaml with one key of its `mpc:` section set to another value, parsed: the
// parser's error, or "(no error)". For the tests of a key's bounds and of the place its error names.
#include <fstream>
#include <sstream>
#include <string>

#include "rigmpc/model/yaml_node.hpp"
#include "rigmpc/mpc/mpc_config.hpp"

namespace rigmpc::testing {

inline std::string MpcConfigError(const std::string& key, const std::string& value) {
  std::ifstream file(RIGMPC_SOURCE_DIR "/config/rig.yaml");
  std::stringstream text;
  text << file.rdbuf();
  std::string rig = text.str();
  const std::string line = "  " + key + ": ";
  const std::size_t at = rig.find(line);
  if (at == std::string::npos) return "rig.yaml has no '" + line + "'";
  const std::size_t from = at + line.size();
  const std::size_t end = rig.find_first_of(" \n", from);
  rig.replace(from, (end == std::string::npos ? rig.size() : end) - from, value);
  try {
    ParseMpcConfig(YamlNode::LoadString(rig, "rig.yaml")["mpc"]);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace rigmpc::testing
