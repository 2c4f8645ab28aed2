#include "rigmpc/estimator/learnt_plant.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "rigmpc/model/friction.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

LearntPlant FromNode(const YamlNode& root) {
  if (!root.IsMap()) root.Fail("expected a map of the learnt values (rigmpc run --learnt writes one)");
  root.CheckKeys({"ts", "command_delay_ticks", "command_delay_std", "shaft_fraction", "shaft_fraction_std",
                  "friction_size"});
  LearntPlant l;
  l.ts = ReadInRange(root, "ts", 1e-6, 1.0);
  l.command_delay_ticks = ReadInRange(root, "command_delay_ticks", 0.0, kMaxCommandDelayTicks + kMaxUnstatedDelayTicks);
  l.command_delay_std = ReadInRange(root, "command_delay_std", 0.0, kMaxUnstatedDelayTicks);
  l.shaft_fraction = ReadInRange(root, "shaft_fraction", 0.0, 1.0);
  l.shaft_fraction_std = ReadInRange(root, "shaft_fraction_std", 0.0, 1.0);
  l.friction_size = ReadInRange(root, "friction_size", FrictionModel::kMinFrictionScale, FrictionModel::kMaxFrictionScale);
  return l;
}

}  // namespace

LearntPlant LoadLearntPlant(const std::string& path) { return FromNode(YamlNode::LoadFile(path)); }

LearntPlant ParseLearntPlant(const std::string& text, const std::string& name) {
  return FromNode(YamlNode::LoadString(text, name));
}

void SaveLearntPlant(const LearntPlant& l, const std::string& path) {
  std::ostringstream out;
  out << std::setprecision(6)
      << "# What rigmpc's estimator learnt about this rig in a run (rigmpc run --learnt): the next run\n"
         "# starts from it. Delete the file to learn from the config again.\n"
      << "ts: " << l.ts << "   # the sample time [s] the delay is counted in\n"
      << "command_delay_ticks: " << l.command_delay_ticks << "   # the whole command delay, stated and learnt\n"
      << "command_delay_std: " << l.command_delay_std << "\n"
      << "shaft_fraction: " << l.shaft_fraction << "   # of the friction on the shaft (0: per drive)\n"
      << "shaft_fraction_std: " << l.shaft_fraction_std << "\n"
      << "friction_size: " << l.friction_size << "   # of the config's dead zones and shaft friction\n";
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << out.str();
    f.flush();
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + ec.message());
  }
}

}  // namespace rigmpc
