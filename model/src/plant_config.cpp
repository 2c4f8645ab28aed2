#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {
namespace {

FirstOrderModel ParseModel(const YamlNode& node, const std::string& name, double sign) {
  node.CheckKeys({"A0", "tau", "op_command", "op_speed"});
  FirstOrderModel m;
  m.name = name;
  m.A0 = ReadPositive(node, "A0");
  m.tau = ReadPositive(node, "tau");
  m.op_command = ReadInRange(node, "op_command", -10.0, 10.0);
  m.op_speed = ReadInRange(node, "op_speed", -10.0, 10.0);
  if (m.op_speed * sign <= 0)
    node["op_speed"].Fail(std::string("must be ") + (sign > 0 ? "> 0" : "< 0") +
                          " for the " + (sign > 0 ? "positive" : "negative") + " region");
  return m;
}

}  // namespace

PlantConfig ParsePlantConfig(const YamlNode& plant) {
  plant.CheckKeys({"ts", "speed_limit", "motors"});
  PlantConfig cfg;
  cfg.ts = ReadInRange(plant, "ts", 1e-4, 1.0);
  cfg.speed_limit = ReadPositive(plant, "speed_limit");
  const auto motors = plant["motors"].Items();
  if (motors.size() != 2) plant["motors"].Fail("expected 2 motors, got " + std::to_string(motors.size()));
  for (std::size_t i = 0; i < 2; ++i) {
    const YamlNode& m = motors[i];
    m.CheckKeys({"command_limits", "dead_zone", "positive", "negative"});
    MotorConfig& out = cfg.motors[i];
    const auto limits = m["command_limits"].AsDoubles();
    if (limits.size() != 2 || !(limits[0] < 0 && limits[1] > 0))
      m["command_limits"].Fail("expected [min, max] with min < 0 < max");
    out.command_min = limits[0];
    out.command_max = limits[1];
    out.dead_zone = ReadNonNegative(m, "dead_zone");
    const std::string n = std::to_string(i + 1);
    out.positive = ParseModel(m["positive"], "G" + n + "+", +1);
    out.negative = ParseModel(m["negative"], "G" + n + "-", -1);
  }
  return cfg;
}

PlantConfig ReportPlantConfig() {
  PlantConfig cfg;
  cfg.motors[0].dead_zone = 1.04;
  cfg.motors[0].positive = {"G1+", 24.88, 1.915, 1.13, 2.15};
  cfg.motors[0].negative = {"G1-", 24.31, 1.85, -1.1, -1.494};
  cfg.motors[1].dead_zone = 1.0;
  cfg.motors[1].positive = {"G2+", 19.51, 1.7, 1.1, 2.4};
  cfg.motors[1].negative = {"G2-", 26.86, 2.09, -1.1, -2.51};
  return cfg;
}

}  // namespace rigmpc
