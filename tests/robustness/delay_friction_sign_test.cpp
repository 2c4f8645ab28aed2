// A stated delay of two ticks on a sine through zero: the command the MPC writes now acts two ticks
// on, and the shaft friction it takes into the disturbance must oppose the motion of those ticks
// (the speed predicted through the delay), not the motion of the estimate now. At each reversal
// the two differ in sign for two ticks, and the friction taken the wrong way cut the crests.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "rigmpc/control/metrics.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/model/plant_family.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"
#include "rigmpc/mpc/mpc_config.hpp"

namespace rigmpc {
namespace {

const std::string kSource = RIGMPC_SOURCE_DIR;

TEST(StatedDelayThroughZero, TheFrictionOpposesTheMotionTheCommandMeets) {
  const PlantFamily family = LoadPlantFamily(kSource + "/config/plants/family.yaml");
  const RigConfigFile rig = LoadRigConfig(kSource + "/config/rig.yaml");
  for (FamilyPlant p : family.plants) {
    // sample:42: 0.88 x the friction, all on the shaft, one unstated tick (learnt) and two stated.
    if (p.name != "sample:42") continue;
    EXPECT_EQ(p.knobs.at("friction_on_shaft"), 1.0);
    EXPECT_EQ(p.knobs.at("command_delay_ticks"), 1.0);
    p.emulator.command_delay_ticks += 2;
    SimulationSetup setup = LoadSimulationSetup(rig, p.emulator);
    setup.plant.command_delay_ticks = 2;
    MpcController mpc(setup.plant, ParseMpcConfig(rig.root["mpc"]));
    const SimulationRun run = Simulate(mpc, setup, LoadScenario(kSource + "/config/scenarios/sine_4hz_zero.yaml"));
    ASSERT_EQ(run.loop.reason, StopReason::kScenarioEnd);
    std::vector<double> t, y, r;
    for (const TickRecord& rec : run.records) {
      t.push_back(rec.t);
      y.push_back(rec.y_true);
      r.push_back(rec.r);
    }
    double gain_db = 0.0, phase_deg = 0.0;
    GainPhase(FitSinusoid(t, y, 4.0, 1.0, 3.25), FitSinusoid(t, r, 4.0, 1.0, 3.25), gain_db, phase_deg);
    // On the true speed -0.14 dB, +4.1 deg (-3.1 deg on the tachometer, a tick later); with the
    // estimate's motion, -0.51 dB. The phase bound guards against trading one for the other.
    EXPECT_LT(std::abs(gain_db), 0.3);
    EXPECT_LT(std::abs(phase_deg), 6.0);
    return;
  }
  FAIL() << "no sample:42 in the family";
}

}  // namespace
}  // namespace rigmpc
