// What the estimator learnt, carried to the next run (estimator/learnt_plant.hpp): the file round
// trip, every bad value against its error, and a Reset that starts from it where the config learns.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "estimator_test_util.hpp"
#include "rigmpc/estimator/learnt_plant.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

namespace fs = std::filesystem;

// The shipped estimator learning none of the delay, the friction structure and its size.
EstimatorConfig NotLearning() {
  EstimatorConfig c = test::ShippedEstimatorWithFrictionModel();
  c.command_delay_std = 0.0;
  c.friction_structure_std = 0.0;
  c.learn_friction_size = false;
  return c;
}

LearntPlant Sample() { return {0.005, 1.04, 0.08, 0.75, 0.05, 0.8}; }

std::string Text(const LearntPlant& l) {
  return "ts: " + std::to_string(l.ts) + "\ncommand_delay_ticks: " + std::to_string(l.command_delay_ticks) +
         "\ncommand_delay_std: " + std::to_string(l.command_delay_std) +
         "\nshaft_fraction: " + std::to_string(l.shaft_fraction) +
         "\nshaft_fraction_std: " + std::to_string(l.shaft_fraction_std) +
         "\nfriction_size: " + std::to_string(l.friction_size) + "\n";
}

TEST(LearntPlant, WhatIsWrittenIsReadBack) {
  const fs::path dir = fs::temp_directory_path() / "rigmpc_learnt_test";
  fs::create_directories(dir);
  const std::string path = (dir / "rig.learnt.yaml").string();
  SaveLearntPlant({0.01, 9.0, 1.0, 0.0, 0.5, 1.5}, path);
  SaveLearntPlant(Sample(), path);  // over the old one
  const LearntPlant l = LoadLearntPlant(path);
  EXPECT_NEAR(l.ts, 0.005, 1e-12);
  EXPECT_NEAR(l.command_delay_ticks, 1.04, 1e-9);
  EXPECT_NEAR(l.command_delay_std, 0.08, 1e-9);
  EXPECT_NEAR(l.shaft_fraction, 0.75, 1e-9);
  EXPECT_NEAR(l.shaft_fraction_std, 0.05, 1e-9);
  EXPECT_NEAR(l.friction_size, 0.8, 1e-9);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  fs::remove_all(dir);
}

TEST(LearntPlant, AnUnwritablePathIsAnError) {
  EXPECT_THROW(SaveLearntPlant(Sample(), "/nonexistent_dir_of_rigmpc/rig.learnt.yaml"), std::runtime_error);
}

struct BadLearnt {
  std::string text;
  std::string where;  // "line:col: field"
  std::string what;
};

class LearntPlantBad : public ::testing::TestWithParam<BadLearnt> {};

TEST_P(LearntPlantBad, NamesTheLineAndTheField) {
  const BadLearnt& c = GetParam();
  try {
    (void)ParseLearntPlant(c.text, "rig.learnt.yaml");
    FAIL() << "accepted: " << c.text;
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("rig.learnt.yaml:" + c.where), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.what), std::string::npos) << msg;
  }
}

std::string With(const std::string& key, const std::string& value) {
  std::string t = Text(Sample());
  const auto at = t.find(key + ": ");
  const auto end = t.find('\n', at);
  return t.replace(at, end - at, key + ": " + value);
}

INSTANTIATE_TEST_SUITE_P(
    EveryField, LearntPlantBad,
    ::testing::Values(BadLearnt{With("ts", "0"), "1:5: ts", "must be in [1e-06, 1]"},
                      BadLearnt{With("command_delay_ticks", "-0.5"), "2:22: command_delay_ticks", "must be in [0, 10]"},
                      BadLearnt{With("command_delay_ticks", "11"), "2:22: command_delay_ticks", "must be in [0, 10]"},
                      BadLearnt{With("command_delay_ticks", ".nan"), "2:22: command_delay_ticks", "finite"},
                      BadLearnt{With("command_delay_std", "3"), "3:20: command_delay_std", "must be in [0, 2]"},
                      BadLearnt{With("shaft_fraction", "1.2"), "4:17: shaft_fraction", "must be in [0, 1]"},
                      BadLearnt{With("shaft_fraction_std", "-1"), "5:21: shaft_fraction_std", "must be in [0, 1]"},
                      BadLearnt{With("friction_size", "0.1"), "6:16: friction_size", "must be in [0.25, 1.5]"},
                      BadLearnt{With("friction_size", "big"), "6:16: friction_size", "expected a number"},
                      BadLearnt{Text(Sample()) + "gain: 1.1\n", "7:1: gain", "unknown key"},
                      BadLearnt{"ts: 0.005\ncommand_delay_ticks: 1\n", "1:1: ", "missing key"},
                      BadLearnt{"[1, 2]\n", "1:1: ", "expected a map"}));

TEST(LearntPlant, AMissingFileIsAnError) {
  EXPECT_THROW((void)LoadLearntPlant("/nonexistent_dir_of_rigmpc/rig.learnt.yaml"), ConfigError);
}

TEST(LearntPrior, EveryResetStartsFromItWhereTheConfigLearns) {
  PlantConfig plant = test::ShippedPlant();
  plant.command_delay_ticks = 2;  // stated: the file's 1.04 ticks is 0.96 less
  SpeedEstimator est(plant, test::ShippedEstimatorWithFrictionModel());
  est.Reset(0.0);
  EXPECT_EQ(est.command_delay(), 2.0);
  EXPECT_EQ(est.shaft_fraction(), 0.0);  // plant.friction: per_drive
  EXPECT_EQ(est.friction_scale(), 1.0);
  est.set_learnt_prior(Sample());
  for (int run = 0; run < 2; ++run) {
    est.Reset(0.0);
    EXPECT_NEAR(est.command_delay(), 1.04, 1e-12);
    EXPECT_NEAR(est.unstated_delay_std(), 0.08, 1e-12);
    EXPECT_NEAR(est.shaft_fraction(), 0.75, 1e-12);
    EXPECT_NEAR(est.shaft_fraction_std(), 0.05, 1e-12);
    EXPECT_NEAR(est.friction_scale(), 0.8, 1e-12);
    const LearntPlant l = est.learnt();
    EXPECT_NEAR(l.command_delay_ticks, 1.04, 1e-12);
    EXPECT_NEAR(l.friction_size, 0.8, 1e-12);
    for (int k = 0; k < 50; ++k) est.Update(0.0, true, 0.0, 0.0);  // at rest: nothing to learn
  }
  est.set_learnt_prior(std::nullopt);
  est.Reset(0.0);
  EXPECT_EQ(est.command_delay(), 2.0);
  EXPECT_EQ(est.friction_scale(), 1.0);
}

TEST(LearntPrior, ItHoldsBeforeTheFirstResetAndWithinTheDelaysRange) {
  SpeedEstimator est(test::ShippedPlant(), test::ShippedEstimatorWithFrictionModel());
  LearntPlant l = Sample();
  l.command_delay_ticks = 3.0;  // the config states none: at most kMaxUnstatedDelayTicks learnt
  est.set_learnt_prior(l);
  EXPECT_NEAR(est.command_delay(), 2.0, 1e-12);
  EXPECT_NEAR(est.learnt().friction_size, 0.8, 1e-12);
}

TEST(LearntPrior, AWiderSizeOnlyPerDriveAndWithinTheConfigsBound) {
  SpeedEstimator est(test::ShippedPlant(), test::ShippedEstimatorWithFrictionModel());
  LearntPlant l = Sample();
  l.friction_size = 1.5;
  est.set_learnt_prior(l);  // 75 % on the shaft: a wider friction is one per drive
  EXPECT_EQ(est.friction_scale(), 1.0);
  l.shaft_fraction = 0.0;
  est.set_learnt_prior(l);
  EXPECT_GT(est.friction_scale(), 1.0);
  EXPECT_LE(est.friction_scale(), 1.5);
}

TEST(LearntPrior, WhatAConfigDoesNotLearnGoesOutAsUnknown) {
  SpeedEstimator off(test::ShippedPlant(), NotLearning());
  off.Reset(0.0);
  const LearntPlant l = off.learnt();
  EXPECT_EQ(l.command_delay_std, 2.0);
  EXPECT_EQ(l.shaft_fraction_std, 1.0);
  EXPECT_EQ(l.friction_size, 1.0);
  // A config that learns them starts from its own priors' stds.
  const EstimatorConfig on = test::ShippedEstimatorWithFrictionModel();
  SpeedEstimator next(test::ShippedPlant(), on);
  next.set_learnt_prior(l);
  next.Reset(0.0);
  EXPECT_NEAR(next.unstated_delay_std(), on.command_delay_std, 1e-12);
  EXPECT_NEAR(next.shaft_fraction_std(), on.friction_structure_std, 1e-12);
}

TEST(LearntPrior, WhatTheConfigDoesNotLearnStaysTheConfigs) {
  SpeedEstimator est(test::ShippedPlant(), NotLearning());
  est.set_learnt_prior(Sample());
  est.Reset(0.0);
  EXPECT_EQ(est.command_delay(), 0.0);
  EXPECT_EQ(est.shaft_fraction(), 0.0);
  EXPECT_EQ(est.friction_scale(), 1.0);
}

TEST(LearntPrior, AStdAboveTheConfigsIsTheConfigs) {
  EstimatorConfig c = test::ShippedEstimatorWithFrictionModel();
  SpeedEstimator est(test::ShippedPlant(), c);
  est.set_learnt_prior(LearntPlant{0.005, 0.5, 2.0, 0.5, 1.0, 1.0});
  est.Reset(0.0);
  EXPECT_NEAR(est.unstated_delay_std(), c.command_delay_std, 1e-12);
  EXPECT_NEAR(est.shaft_fraction_std(), c.friction_structure_std, 1e-12);
}

}  // namespace
}  // namespace rigmpc
