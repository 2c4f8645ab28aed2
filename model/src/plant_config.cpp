#include "rigmpc/model/plant_config.hpp"

#include <cmath>
#include <cstdio>

#include "rigmpc/model/hard_limits.hpp"

namespace rigmpc {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// One direction of plant.motors[i].static_characteristic: [[command, speed], ...] by increasing
// |command| with commands and speeds of the direction's sign, |command| inside the command limit,
// |speed| strictly increasing, and a zero crossing of the first two points at a positive |command|.
std::vector<CharacteristicPoint> ParseCharacteristic(const YamlNode& list, double sign, double command_limit) {
  const std::vector<YamlNode> items = list.Items();
  if (items.size() < 2 || items.size() > kMaxCharacteristicPoints)
    list.Fail("expected 2 to " + std::to_string(kMaxCharacteristicPoints) + " points [command, speed], got " +
              std::to_string(items.size()));
  const char* side = sign > 0 ? "> 0" : "< 0";
  std::vector<CharacteristicPoint> points;
  for (const YamlNode& item : items) {
    const std::vector<double> pair = item.AsDoubles();
    if (pair.size() != 2) item.Fail("expected [command, speed], got " + std::to_string(pair.size()) + " numbers");
    const CharacteristicPoint p{pair[0], pair[1]};
    if (p.command * sign <= 0) item.Fail(std::string("command must be ") + side + ", got " + Num(p.command));
    if (p.speed * sign <= 0) item.Fail(std::string("speed must be ") + side + ", got " + Num(p.speed));
    if (std::abs(p.command) > command_limit)
      item.Fail("command must be inside the command limit " + Num(command_limit) + ", got " + Num(p.command));
    if (!points.empty() && !(std::abs(p.command) > std::abs(points.back().command)))
      item.Fail("|command| must increase along the list, got " + Num(p.command) + " after " +
                Num(points.back().command));
    if (!points.empty() && !(std::abs(p.speed) > std::abs(points.back().speed)))
      item.Fail("|speed| must increase along the list, got " + Num(p.speed) + " after " + Num(points.back().speed));
    points.push_back(p);
  }
  const double zero = CharacteristicZeroCrossing(points);
  if (!(zero * sign > 0))
    list.Fail("the first two points reach zero speed at a command of " + Num(zero) + " V: must be " + side);
  return points;
}

FirstOrderModel ParseModel(const YamlNode& node, const std::string& name, double sign) {
  node.CheckKeys({"A0", "tau", "op_command", "op_speed"});
  FirstOrderModel m;
  m.name = name;
  m.A0 = ReadPositive(node, "A0");
  m.tau = ReadPositive(node, "tau");
  m.op_command = ReadInRange(node, "op_command", -kDriveRating, kDriveRating);
  m.op_speed = ReadInRange(node, "op_speed", -10.0, 10.0);
  if (m.op_speed * sign <= 0)
    node["op_speed"].Fail(std::string("must be ") + (sign > 0 ? "> 0" : "< 0") +
                          " for the " + (sign > 0 ? "positive" : "negative") + " region");
  return m;
}

}  // namespace

PlantConfig ParsePlantConfig(const YamlNode& plant) {
  plant.CheckKeys({"ts", "speed_limit", "command_delay_ticks", "friction", "motors"});
  PlantConfig cfg;
  cfg.ts = ReadInRange(plant, "ts", 1e-4, 1.0);
  cfg.speed_limit = plant["speed_limit"].AsDouble();
  if (!(cfg.speed_limit > 0 && cfg.speed_limit <= kSpeedLimit))
    plant["speed_limit"].Fail("must be in (0, " + Num(kSpeedLimit) + "]: the rig's feasible speed is a hard limit, got " +
                              Num(cfg.speed_limit));
  if (const auto delay = plant.Optional("command_delay_ticks")) {
    const long v = delay->AsInt();
    if (v < 0 || v > kMaxCommandDelayTicks)
      delay->Fail("must be an integer in [0, " + std::to_string(kMaxCommandDelayTicks) + "], got " + std::to_string(v));
    cfg.command_delay_ticks = static_cast<int>(v);
  }
  if (const auto friction = plant.Optional("friction")) {
    const std::string v = friction->AsString();
    if (v != "per_drive" && v != "shaft") friction->Fail("expected per_drive or shaft, got '" + v + "'");
    cfg.friction_on_shaft = v == "shaft";
  }
  const auto motors = plant["motors"].Items();
  if (motors.size() != 2) plant["motors"].Fail("expected 2 motors, got " + std::to_string(motors.size()));
  for (std::size_t i = 0; i < 2; ++i) {
    const YamlNode& m = motors[i];
    m.CheckKeys({"command_limits", "dead_zone", "positive", "negative", "static_characteristic"});
    MotorConfig& out = cfg.motors[i];
    const auto limits = m["command_limits"].AsDoubles();
    if (limits.size() != 2 || !(limits[0] < 0 && limits[1] > 0))
      m["command_limits"].Fail("expected [min, max] with min < 0 < max");
    if (limits[0] < -kDriveRating || limits[1] > kDriveRating)
      m["command_limits"].Fail("must lie within the drive rating [-" + Num(kDriveRating) + ", " + Num(kDriveRating) +
                               "] (a hard limit), got [" + Num(limits[0]) + ", " + Num(limits[1]) + "]");
    out.command_min = limits[0];
    out.command_max = limits[1];
    out.dead_zone = ReadNonNegative(m, "dead_zone");
    const std::string n = std::to_string(i + 1);
    out.positive = ParseModel(m["positive"], "G" + n + "+", +1);
    out.negative = ParseModel(m["negative"], "G" + n + "-", -1);
    if (const auto sc = m.Optional("static_characteristic")) {
      sc->CheckKeys({"positive", "negative"});
      if (const auto p = sc->Optional("positive")) out.characteristic_positive = ParseCharacteristic(*p, +1, out.command_max);
      if (const auto q = sc->Optional("negative")) out.characteristic_negative = ParseCharacteristic(*q, -1, -out.command_min);
    }
  }
  return cfg;
}

double CharacteristicZeroCrossing(const std::vector<CharacteristicPoint>& points) {
  const CharacteristicPoint& p = points.at(0);
  const CharacteristicPoint& q = points.at(1);
  return p.command - p.speed * (q.command - p.command) / (q.speed - p.speed);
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
