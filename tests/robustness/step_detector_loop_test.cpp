// The step detector in the MPC's loop on plants unlike the model: the loop's own command changes meet
// a gain, dead band or friction error whose innovations look like a step of d at the change (the
// answer to a brake step, a reference step). Each brake step is taken once; reference steps and
// sines are no brakes.
#include <gtest/gtest.h>

#include <string>

#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/model/plant_family.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"
#include "rigmpc/mpc/mpc_config.hpp"

namespace rigmpc {
namespace {

const std::string kSource = RIGMPC_SOURCE_DIR;

long ChangesOn(const std::string& plant, const std::string& scenario) {
  const PlantFamily family = LoadPlantFamily(kSource + "/config/plants/family.yaml", 0);
  const RigConfigFile rig = LoadRigConfig(kSource + "/config/rig.yaml");
  for (const FamilyPlant& p : family.plants) {
    if (p.name != plant) continue;
    const SimulationSetup setup = LoadSimulationSetup(rig, p.emulator);
    MpcController mpc(setup.plant, ParseMpcConfig(rig.root["mpc"]));
    const SimulationRun run = Simulate(mpc, setup, LoadScenario(kSource + "/config/scenarios/" + scenario));
    EXPECT_EQ(run.loop.reason, StopReason::kScenarioEnd) << scenario;
    return run.disturbance_changes;
  }
  ADD_FAILURE() << "no " << plant << " in the family";
  return -1;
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
