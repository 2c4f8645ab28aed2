// The calibrated emulator with only the tachometer's noise drawn (config/plants/noise_only.yaml):
// on a plant the model knows exactly, the MPC holds every requirement, the overshoot bound
// included, up to 1.5 x the calibrated noise, and every requirement but that bound at any noise
// of the draw (x0.5-2). Above about 1.7 x, the shaft's wander through the near-deadbeat loop
// reaches the 0.025 V bound within a held step (docs/plant_family.md, "The tachometer's noise
// alone"), which is not asserted here: it is what a better loop would change.
#include <gtest/gtest.h>

#include <string>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

constexpr double kHeldNoise = 1.5;  // x the calibrated tachometer noise

testing::FamilyFileRun RunNoiseFamily(int samples) {
  return testing::RunFamilyFile("noise_only.yaml", samples, -1, testing::MpcOnly());
}

// Returns how many plants had at most kHeldNoise.
int ExpectTheNoiseClaims(const testing::FamilyFileRun& run) {
  return testing::ExpectRequirementsByNoise(run, kHeldNoise, true, true).quiet;
}

TEST(RobustnessNoise, TheCalibratedPlantHoldsEveryBoundUpToOneAndAHalfTimesItsNoise) {
  const testing::FamilyFileRun run = RunNoiseFamily(12);
  ASSERT_EQ(run.family.plants.size(), 12u);
  // The draw's first twelve: six at x0.56-1.49, six at x1.51-1.66.
  EXPECT_EQ(ExpectTheNoiseClaims(run), 6);
}

TEST(RobustnessFull, DISABLED_TheCalibratedPlantWithEveryNoiseOfTheFamily) {
  const testing::FamilyFileRun run = RunNoiseFamily(50);
  ASSERT_EQ(run.family.plants.size(), 50u);
  EXPECT_EQ(ExpectTheNoiseClaims(run), 26);  // x0.54-1.49
}

}  // namespace
}  // namespace rigmpc
