#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {

ConfigOverride ParseConfigOverride(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    throw ConfigError("--set " + text + ": expected KEY=VALUE, e.g. mpc.horizon=50");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

RigConfigFile LoadRigConfig(const std::string& path, const std::vector<ConfigOverride>& overrides) {
  YamlNode root = YamlNode::LoadFile(path);
  for (const ConfigOverride& o : overrides) root.Override(o.path, o.value);
  root.CheckKeys({"plant", "estimator", "mpc", "pi", "lqr", "lqi", "supervisor", "io", "loop", "logger"});
  PlantConfig plant = ParsePlantConfig(root["plant"]);
  return {std::move(root), plant};
}

}  // namespace rigmpc
