// The step detector in the MPC's loop on plants unlike the model: the loop's own command changes meet
// a gain, dead band or friction error whose innovations look like a step of d at the change (the
// answer to a brake step, a reference step). Each brake step is taken once; reference steps and
// sines are no brakes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

long ChangesOn(const std::string& plant, const std::string& scenario) {
  const auto r = testing::RunFamilyPlant(plant, scenario);
  if (!r) return -1;
  EXPECT_EQ(r->run.loop.reason, StopReason::kScenarioEnd) << scenario;
  return r->run.disturbance_changes;
}

TEST(StepDetectorInTheLoop, ReferenceStepsAndSinesOnStrongerDrivesAreNoBrakes) {
  for (const char* scenario : {"steps_small.yaml", "steps_large.yaml", "sine_4hz_pos3.yaml"})
    EXPECT_EQ(ChangesOn("corner:strong_fast", scenario), 0) << scenario;
}

TEST(StepDetectorInTheLoop, EachBrakeStepIsTakenOnce) {
  // brake_steps.yaml: six brake steps on and off. Without the rule that a step's onset finds the
  // command steady, the loop's answer to one is taken as another (7 or 8 here).
  for (const char* plant : {"corner:strong_fast", "corner:shaft_friction_strong", "corner:eddy_brake"})
    EXPECT_EQ(ChangesOn(plant, "brake_steps.yaml"), 6) << plant;
}

// The peak and recovery of brake_steps' six brakes on `plant`, the worst of each.
struct BrakeWorst {
  double peak{0.0}, recovery{0.0};
};
BrakeWorst BrakesOn(const std::string& plant, const std::vector<std::string>& overrides) {
  const auto r = testing::RunFamilyPlant(plant, "brake_steps.yaml", 0, overrides);
  if (!r) return {};
  EXPECT_EQ(r->run.loop.reason, StopReason::kScenarioEnd);
  BrakeWorst w;
  for (const BrakeMetric& b : testing::MetricsOf(*r, "brake_steps.yaml").brakes) {
    w.peak = std::max(w.peak, b.peak_dev);
    w.recovery = std::max(w.recovery, std::isfinite(b.recovery_s) ? b.recovery_s : 1e9);
  }
  return w;
}

TEST(StepDetectorInTheLoop, ABrakeFoundFromItsFirstTicksIsCompletedAtOnce) {
  // sample:35 meets the 0.8 V brake at -3 V: found from its first two ticks, the step is about half
  // its size; without its covariance the rest came at d's random-walk pace and the shaft sat low (d
  // 0.44 of 0.95 V for 60 ms); at the threshold of 40 the step was found a tick later, closer.
  // Measured worst peak / recovery: 0.051 V / 0 s; 0.099 V / 0.085 s without the covariance; 0.056 V
  // / 0 s at 40 without it.
  const BrakeWorst shipped = BrakesOn("sample:35", {});
  const BrakeWorst without = BrakesOn("sample:35", {"estimator.change_covariance=false"});
  const BrakeWorst later =
      BrakesOn("sample:35", {"estimator.change_covariance=false", "estimator.change_threshold=40"});
  std::printf("sample:35 brake_steps, worst peak / recovery: %.3f V / %.3f s shipped, %.3f / %.3f without the "
              "covariance, %.3f / %.3f at threshold 40 without it\n", shipped.peak, shipped.recovery, without.peak,
              without.recovery, later.peak, later.recovery);
  EXPECT_LT(shipped.recovery, without.recovery);
  EXPECT_LT(shipped.peak, later.peak);
  EXPECT_LE(shipped.recovery, later.recovery);
}

}  // namespace
}  // namespace rigmpc
