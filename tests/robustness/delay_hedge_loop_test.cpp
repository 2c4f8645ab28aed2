// The delay hedge in closed loop (mpc.delay_hedge_margin): a run's first step from rest on plants
// with a tick of delay the config does not state lands with less than half the plain MPC's
// overshoot (it brakes a tick late, then rings), or within the bound; on the calibrated emulator (no
// delay) the first step is no slower. Not on every such plant: sample:34 (0.86 x the friction, per
// drive) overshoots 5.6 % hedged, 3.2 % plain (docs/plant_family.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

constexpr const char* kScenario = "steps_from_rest.yaml";  // 0 -> 1 V at 0.2 s first
constexpr double kBoundPct = 2.5;                          // max(2 %, 0.025 V) of a 1 V step

StepMetric FirstStep(const std::string& plant, bool hedge) {
  const auto run = testing::RunFamilyPlant(plant, kScenario, 0,
                                           hedge ? std::vector<std::string>{} : std::vector<std::string>{"mpc.delay_hedge_margin=0"});
  if (!run) return {};
  return testing::MetricsOf(*run, kScenario).steps.at(0);
}

TEST(DelayHedgeLoop, TheFirstStepFromRestAtAnUnstatedTickOvershootsLess) {
  for (const char* plant : {"corner:weak_slow_delayed", "sample:11", "sample:49"}) {
    const auto run = testing::RunFamilyPlant(plant, kScenario);
    ASSERT_TRUE(run);
    EXPECT_EQ(run->knobs.at("command_delay_ticks"), 1.0) << plant;
    const StepMetric on = FirstStep(plant, true), off = FirstStep(plant, false);
    std::printf("%s 0 -> 1 V: overshoot %.1f %% hedged, %.1f %% plain; settling %.3f / %.3f s\n", plant,
                on.overshoot_pct, off.overshoot_pct, on.settling_s, off.settling_s);
    EXPECT_TRUE(on.overshoot_pct <= kBoundPct || on.overshoot_pct < 0.5 * off.overshoot_pct) << plant;
    EXPECT_GT(off.overshoot_pct, kBoundPct) << plant;
    EXPECT_LT(on.settling_s, 0.5) << plant;
  }
}

TEST(DelayHedgeLoop, WithoutADelayTheFirstStepIsNoSlower) {
  const StepMetric on = FirstStep("corner:calibrated", true), off = FirstStep("corner:calibrated", false);
  std::printf("calibrated 0 -> 1 V: overshoot %.1f / %.1f %%, settling %.3f / %.3f s (hedged / plain)\n",
              on.overshoot_pct, off.overshoot_pct, on.settling_s, off.settling_s);
  EXPECT_LE(on.overshoot_pct, kBoundPct);
  EXPECT_LE(on.settling_s, off.settling_s + 0.02);
}

}  // namespace
}  // namespace rigmpc
