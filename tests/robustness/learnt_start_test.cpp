// A run that starts from what the last run on the same plant learnt (rigmpc run --learnt,
// rigmpc robustness --warm): the run's first approach lands with the delay and the friction that
// run learnt.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

// sample:19: a tick of delay the config does not state, 0.83 x the friction, half of it on the
// shaft. Cold, its first step from rest to 1 V overshoots 4.2 % (the approach, before the delay is
// learnt, brakes a tick late even with the delay hedge); after the main job (demo) on the same
// plant the run starts from the delay, the structure and the size that one learnt.
TEST(LearntStart, TheFirstStepOfTheNextRunLandsWithinTheBound) {
  const std::string scenario = "steps_from_rest.yaml";
  const auto first = testing::RunFamilyPlant("sample:19", "demo.yaml");
  ASSERT_TRUE(first);
  const LearntPlant& l = first->run.learnt;
  std::printf("sample:19 after demo: delay %.2f ticks (std %.2f), %.0f %% on the shaft, size %.2f\n",
              l.command_delay_ticks, l.command_delay_std, 100.0 * l.shaft_fraction, l.friction_size);
  EXPECT_NEAR(l.command_delay_ticks, 1.0, 0.25);
  EXPECT_NEAR(l.shaft_fraction, 0.5, 0.2);
  EXPECT_LT(l.friction_size, 0.95);
  const auto cold = testing::RunFamilyPlant("sample:19", scenario);
  const auto warm = testing::RunFamilyPlant("sample:19", scenario, 0, {}, {}, -1, l);
  ASSERT_TRUE(cold && warm);
  const double os_cold = testing::MetricsOf(*cold, scenario).steps.at(0).overshoot_pct;
  const double os_warm = testing::MetricsOf(*warm, scenario).steps.at(0).overshoot_pct;
  std::printf("sample:19 0 -> 1 V: overshoot %.1f %% cold, %.1f %% from what demo learnt\n", os_cold, os_warm);
  EXPECT_GT(os_cold, 2.5);  // the bound: max(2 %, 0.025 V) of a 1 V step
  EXPECT_LT(os_warm, 2.5);
}

}  // namespace
}  // namespace rigmpc
