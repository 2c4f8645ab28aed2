#pragma once
// config/rig.yaml: one file, one section per subsystem. The plant section is parsed here; every
// other subsystem parses its own section from `root` (estimator, mpc, pi, lqr, lqi, supervisor, io).

#include <string>
#include <vector>

#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

struct RigConfigFile {
  YamlNode root;
  PlantConfig plant;
};

/// A command-line override of one config value (`--set mpc.horizon=50`), see YamlNode::Override.
struct ConfigOverride {
  std::string path;
  std::string value;
};
/// Parses "KEY=VALUE"; an error names the text.
ConfigOverride ParseConfigOverride(const std::string& text);

/// Loads the file, applies the overrides in order, rejects unknown top-level sections and parses
/// `plant`.
RigConfigFile LoadRigConfig(const std::string& path, const std::vector<ConfigOverride>& overrides = {});

}  // namespace rigmpc
