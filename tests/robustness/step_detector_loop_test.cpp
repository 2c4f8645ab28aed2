// The step detector in the MPC's loop on plants unlike the model: the loop's own command changes meet
// a gain, dead band or friction error whose innovations look like a step of d at the change (the
// answer to a brake step, a reference step). Each brake step is taken once; reference steps and
// sines are no brakes.
#include <gtest/gtest.h>

#include <string>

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

}  // namespace
}  // namespace rigmpc
