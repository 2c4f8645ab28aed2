// The delay hedge in closed loop (mpc.delay_hedge_margin) on config/plants/unstated_tick.yaml: the
// calibrated emulator with one tick of command delay that the config does not state and the
// family's tachometer noise (x0.5-2). Up to 1.25 x the calibrated noise every plant holds every
// requirement, the overshoot bound included, where without the hedge none keeps that bound: a run's
// first approach brakes a tick late. Above it, the hold's wander and the braking landings' chatter
// at the dead band pass 0.025 V on some plants (docs/plant_family.md, "One unstated tick"), which
// is not asserted here. On the calibrated emulator (no delay) the first step is no slower.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

constexpr double kHeldNoise = 1.25;  // x the calibrated tachometer noise
constexpr const char* kScenario = "steps_from_rest.yaml";  // 0 -> 1 V at 0.2 s first
constexpr double kBoundPct = 2.5;                          // max(2 %, 0.025 V) of a 1 V step

testing::FamilyFileRun RunUnstatedTick(int samples, const std::vector<std::string>& overrides = {}) {
  return testing::RunFamilyFile("unstated_tick.yaml", samples, -1, testing::MpcOnly(overrides));
}

// The claims by noise (testing::ExpectRequirementsByNoise), on plants one tick late each.
testing::NoiseSplit ExpectTheClaims(const testing::FamilyFileRun& run, bool bound_held, bool others_everywhere) {
  for (const FamilyPlant& plant : run.family.plants) EXPECT_EQ(plant.emulator.command_delay_ticks, 1) << plant.name;
  return testing::ExpectRequirementsByNoise(run, kHeldNoise, bound_held, others_everywhere);
}

TEST(DelayHedgeLoop, AtAnUnstatedTickEveryQuietPlantKeepsEveryBound) {
  const testing::FamilyFileRun run = RunUnstatedTick(12);
  ASSERT_EQ(run.family.plants.size(), 12u);
  // The draw's first twelve: six at x0.50-1.20, six at x1.68-1.88.
  EXPECT_EQ(ExpectTheClaims(run, true, true).quiet, 6);
}

TEST(DelayHedgeLoop, WithoutTheHedgeNoQuietPlantKeepsTheBound) {
  const testing::FamilyFileRun run = RunUnstatedTick(12, {"mpc.delay_hedge_margin=0"});
  const testing::NoiseSplit split = ExpectTheClaims(run, false, false);
  EXPECT_EQ(split.quiet, 6);
  EXPECT_EQ(split.quiet_in_bound, 0);
}

TEST(RobustnessFull, DISABLED_EveryNoiseOfTheFamilyAtAnUnstatedTick) {
  const testing::FamilyFileRun run = RunUnstatedTick(50);
  ASSERT_EQ(run.family.plants.size(), 50u);
  // x0.50-1.23: 24 plants. Above it, sample:13 (x1.72) settles from rest in 1.07 s on the smoothed
  // tachometer, its noise passing the 0.06 V band at 3 V: the other requirements are not held there.
  EXPECT_EQ(ExpectTheClaims(run, true, false).quiet, 24);
}

StepMetric FirstStep(const std::string& plant, bool hedge) {
  const auto run = testing::RunFamilyPlant(plant, kScenario, 0,
                                           hedge ? std::vector<std::string>{} : std::vector<std::string>{"mpc.delay_hedge_margin=0"});
  if (!run) return {};
  return testing::MetricsOf(*run, kScenario).steps.at(0);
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
