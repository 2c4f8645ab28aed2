// plant.motors[i].static_characteristic (model/plant_config.cpp, model/friction.hpp): optional, and
// each bad input names file, line, column and key path like the rest of the plant section.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kPlant =
    "plant:\n"
    "  ts: 0.005\n"
    "  speed_limit: 6.5\n"
    "  motors:\n"
    "    - command_limits: [-2.5, 2.5]\n"
    "      dead_zone: 1.04\n"
    "      positive: {A0: 24.88, tau: 1.915, op_command: 1.13, op_speed: 2.15}\n"
    "      negative: {A0: 24.31, tau: 1.85, op_command: -1.1, op_speed: -1.494}\n"
    "      static_characteristic:\n"
    "        positive: [[1.10, 1.187], [1.15, 2.782], [1.20, 4.217]]\n"
    "        negative: [[-1.05, -0.226], [-1.10, -1.492]]\n"
    "    - command_limits: [-2.5, 2.5]\n"
    "      dead_zone: 1.0\n"
    "      positive: {A0: 19.51, tau: 1.7, op_command: 1.1, op_speed: 2.4}\n"
    "      negative: {A0: 26.86, tau: 2.09, op_command: -1.1, op_speed: -2.51}\n";

// "line:col" (1-based) of the only occurrence of `needle` in `text`.
std::string At(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  EXPECT_EQ(text.find(needle, pos + 1), std::string::npos) << "ambiguous: " << needle;
  const auto line_start = text.rfind('\n', pos == 0 ? 0 : pos - 1);
  const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n');
  const std::size_t col = line_start == std::string::npos ? pos + 1 : pos - line_start;
  return std::to_string(line) + ":" + std::to_string(col);
}

std::string With(const std::string& from, const std::string& to) {
  std::string t = kPlant;
  const auto pos = t.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) t.replace(pos, from.size(), to);
  return t;
}

std::string PlantError(const std::string& text) {
  try {
    ParsePlantConfig(YamlNode::LoadString(text, "rig.yaml")["plant"]);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

const std::string kPos = "plant.motors[0].static_characteristic.positive";
const std::string kNeg = "plant.motors[0].static_characteristic.negative";
const std::string kPosLine = "[[1.10, 1.187], [1.15, 2.782], [1.20, 4.217]]";

TEST(StaticCharacteristicConfig, LoadsAndIsOptional) {
  const PlantConfig p = ParsePlantConfig(YamlNode::LoadString(kPlant, "rig.yaml")["plant"]);
  ASSERT_EQ(p.motors[0].characteristic_positive.size(), 3u);
  EXPECT_DOUBLE_EQ(p.motors[0].characteristic_positive[1].command, 1.15);
  EXPECT_DOUBLE_EQ(p.motors[0].characteristic_positive[1].speed, 2.782);
  ASSERT_EQ(p.motors[0].characteristic_negative.size(), 2u);
  EXPECT_TRUE(p.motors[1].characteristic_positive.empty());
  EXPECT_TRUE(p.motors[1].characteristic_negative.empty());
  // One direction alone is fine.
  const std::string t = With("        negative: [[-1.05, -0.226], [-1.10, -1.492]]\n", "");
  EXPECT_EQ(PlantError(t), "no error");
}

TEST(StaticCharacteristicConfig, UnknownKey) {
  const std::string t = With("        negative: [[", "        negatve: [[");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "negatve") +
                                        ": plant.motors[0].static_characteristic.negatve: unknown key"));
}

TEST(StaticCharacteristicConfig, WrongTypes) {
  std::string t = With(kPosLine, "1.1");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "1.1\n") + ": " + kPos + ": expected a list"));
  t = With("      static_characteristic:\n        positive: " + kPosLine + "\n        negative: [[-1.05, -0.226], [-1.10, -1.492]]\n",
           "      static_characteristic: [1, 2]\n");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "[1, 2]") +
                                        ": plant.motors[0].static_characteristic: expected a map"));
  t = With("[1.15, 2.782]", "[1.15, fast]");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "fast") + ": " + kPos + "[1][1]: expected a number"));
  t = With("[1.15, 2.782]", "[1.15, 2.782, 3]");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "[1.15, 2.782, 3]") + ": " + kPos +
                                        "[1]: expected [command, speed], got 3 numbers"));
}

TEST(StaticCharacteristicConfig, TooFewOrTooManyPoints) {
  std::string t = With(kPosLine, "[[1.10, 1.187]]");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "[[1.10, 1.187]]") + ": " + kPos +
                                        ": expected 2 to 32 points [command, speed], got 1"));
  std::string many = "[";
  for (int k = 0; k < 33; ++k) many += (k ? ", [" : "[") + std::to_string(1.1 + 0.01 * k) + ", " + std::to_string(1.0 + k) + "]";
  many += "]";
  t = With(kPosLine, many);
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, many) + ": " + kPos + ": expected 2 to 32 points"));
}

TEST(StaticCharacteristicConfig, SignsAndLimits) {
  std::string t = With("[1.15, 2.782]", "[-1.15, 2.782]");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "[-1.15, 2.782]") + ": " + kPos +
                                        "[1]: command must be > 0, got -1.15"));
  t = With("[-1.10, -1.492]", "[-1.10, 1.492]");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "[-1.10, 1.492]") + ": " + kNeg +
                                        "[1]: speed must be < 0, got 1.492"));
  t = With("[1.20, 4.217]", "[2.60, 4.217]");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "[2.60, 4.217]") + ": " + kPos +
                                        "[2]: command must be inside the command limit 2.5, got 2.6"));
}

TEST(StaticCharacteristicConfig, MustIncreaseAwayFromZero) {
  std::string t = With("[1.20, 4.217]", "[1.15, 4.217]");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "[1.15, 4.217]") + ": " + kPos +
                                        "[2]: |command| must increase along the list, got 1.15 after 1.15"));
  t = With("[1.20, 4.217]", "[1.20, 2.5]");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "[1.20, 2.5]") + ": " + kPos +
                                        "[2]: |speed| must increase along the list, got 2.5 after 2.782"));
}

TEST(StaticCharacteristicConfig, TheFirstTwoPointsMustReachZeroSpeedPastZeroCommand) {
  // 0.1 V -> 3 V and 0.2 V -> 3.5 V extrapolate to zero speed at -0.5 V: no dead zone left.
  const std::string t = With(kPosLine, "[[0.1, 3.0], [0.2, 3.5]]");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "[[0.1, 3.0], [0.2, 3.5]]") + ": " + kPos +
                                        ": the first two points reach zero speed at a command of -0.5 V: must be > 0"));
}

}  // namespace
}  // namespace rigmpc
