#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {

RigConfigFile LoadRigConfig(const std::string& path) {
  YamlNode root = YamlNode::LoadFile(path);
  root.CheckKeys({"plant", "estimator", "mpc", "pi", "lqr", "lqi", "supervisor", "io", "loop", "logger"});
  PlantConfig plant = ParsePlantConfig(root["plant"]);
  return {std::move(root), plant};
}

}  // namespace rigmpc
