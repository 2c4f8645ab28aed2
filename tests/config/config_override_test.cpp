// Command-line overrides of config values (`rigmpc sweep --set KEY=VALUE`, YamlNode::Override):
// the value lands where the key path says, the parsers validate it as if it were in the file, and
// every malformed override is an error that names it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/yaml_node.hpp"
#include "rigmpc/mpc/mpc_config.hpp"

namespace rigmpc {
namespace {

using ::testing::HasSubstr;

const std::string kRig = RIGMPC_SOURCE_DIR "/config/rig.yaml";

std::string ErrorOf(const std::vector<ConfigOverride>& overrides) {
  try {
    const RigConfigFile rig = LoadRigConfig(kRig, overrides);
    (void)ParseMpcConfig(rig.root["mpc"]);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigOverride, ParsesKeyEqualsValue) {
  const ConfigOverride o = ParseConfigOverride("mpc.input_weights=[0.002, 0.4]");
  EXPECT_EQ(o.path, "mpc.input_weights");
  EXPECT_EQ(o.value, "[0.002, 0.4]");
  for (const char* bad : {"mpc.horizon", "=5", "mpc.horizon="})
    EXPECT_THROW(ParseConfigOverride(bad), ConfigError) << bad;
}

TEST(ConfigOverride, ReplacesScalarsListsAndSequenceElements) {
  const RigConfigFile base = LoadRigConfig(kRig);
  const RigConfigFile rig = LoadRigConfig(
      kRig, {{"mpc.horizon", "50"}, {"mpc.input_weights", "[0.003, 0.3]"}, {"plant.motors[1].dead_zone", "0.9"},
             {"mpc.motor2_penalty", "l1"}});
  const MpcConfig mpc = ParseMpcConfig(rig.root["mpc"]);
  EXPECT_EQ(mpc.horizon, 50);
  EXPECT_DOUBLE_EQ(mpc.input_weights[0], 0.003);
  EXPECT_DOUBLE_EQ(mpc.input_weights[1], 0.3);
  EXPECT_EQ(mpc.motor2_penalty, Motor2Penalty::kL1);
  EXPECT_DOUBLE_EQ(rig.plant.motors[1].dead_zone, 0.9);
  // Everything else as in the file.
  EXPECT_DOUBLE_EQ(rig.plant.motors[0].dead_zone, base.plant.motors[0].dead_zone);
  EXPECT_EQ(ParseMpcConfig(base.root["mpc"]).horizon, 20);
}

TEST(ConfigOverride, FormulationAndSolverPairings) {
  const auto mpc = [](const std::vector<ConfigOverride>& o) { return ParseMpcConfig(LoadRigConfig(kRig, o).root["mpc"]); };
  EXPECT_EQ(mpc({}).formulation, MpcFormulation::kCondensed);
  EXPECT_EQ(mpc({}).backend, "dense");
  const MpcConfig condensed_ip = mpc({{"mpc.backend", "sparse"}});
  EXPECT_EQ(condensed_ip.formulation, MpcFormulation::kCondensed);
  EXPECT_EQ(condensed_ip.backend, "sparse");
  EXPECT_EQ(mpc({{"mpc.backend", "ipopt"}}).backend, "ipopt");
  const MpcConfig sparse = mpc({{"mpc.formulation", "sparse"}, {"mpc.backend", "sparse"}});
  EXPECT_EQ(sparse.formulation, MpcFormulation::kSparse);
  EXPECT_EQ(sparse.backend, "sparse");
  EXPECT_THAT(ErrorOf({{"mpc.formulation", "sparse"}}),
              HasSubstr("mpc.backend: the sparse formulation solves with the sparse backend, got 'dense'"));
  EXPECT_THAT(ErrorOf({{"mpc.formulation", "sparse"}, {"mpc.backend", "ipopt"}}), HasSubstr("got 'ipopt'"));
  EXPECT_THAT(ErrorOf({{"mpc.backend", "osqp"}}), HasSubstr("mpc.backend: unknown or unavailable QP backend 'osqp'"));
  EXPECT_THAT(ErrorOf({{"mpc.formulation", "banded"}}),
              HasSubstr("mpc.formulation: must be condensed or sparse, got 'banded'"));
}

TEST(ConfigOverride, LaterOverridesWin) {
  const RigConfigFile rig = LoadRigConfig(kRig, {{"mpc.horizon", "50"}, {"mpc.horizon", "30"}});
  EXPECT_EQ(ParseMpcConfig(rig.root["mpc"]).horizon, 30);
}

TEST(ConfigOverride, EveryBadOverrideNamesItsKey) {
  EXPECT_THAT(ErrorOf({{"mcp.horizon", "50"}}), HasSubstr("missing key 'mcp'"));
  EXPECT_THAT(ErrorOf({{"mpc.horizn", "50"}}), HasSubstr("mpc.horizn"));             // unknown key: the parser
  EXPECT_THAT(ErrorOf({{"mpc.horizon", "-3"}}), HasSubstr("mpc.horizon"));           // out of range: the parser
  EXPECT_THAT(ErrorOf({{"mpc.horizon", "[1, 2"}}), HasSubstr("YAML syntax error"));
  EXPECT_THAT(ErrorOf({{"plant.motors[7].dead_zone", "1"}}), HasSubstr("no element 7"));
  EXPECT_THAT(ErrorOf({{"plant.motors[x].dead_zone", "1"}}), HasSubstr("bad index '[x]'"));
  EXPECT_THAT(ErrorOf({{"plant.ts.value", "1"}}), HasSubstr("expected a map"));
  EXPECT_THAT(ErrorOf({{"plant.motors.0.dead_zone", "1"}}), HasSubstr("a list has no key '0': index it as [0]"));
  EXPECT_THAT(ErrorOf({{"plant.motors.first.dead_zone", "1"}}), HasSubstr("index it as [0]"));
  EXPECT_EQ(ErrorOf({{"mpc.horizon", "50"}}), "");
}

}  // namespace
}  // namespace rigmpc
