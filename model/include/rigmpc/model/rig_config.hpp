#pragma once
// config/rig.yaml: one file, one section per subsystem. The plant section is parsed here; every
// other subsystem parses its own section from `root` (estimator, mpc, pi, lqr, lqi, supervisor, io).

#include <string>

#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

struct RigConfigFile {
  YamlNode root;
  PlantConfig plant;
};

/// Loads the file, rejects unknown top-level sections and parses `plant`.
RigConfigFile LoadRigConfig(const std::string& path);

}  // namespace rigmpc
