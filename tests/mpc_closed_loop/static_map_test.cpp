// What the identified static characteristic (plant.motors[i].static_characteristic, model/friction.hpp)
// is for: on the default emulator, whose motor 1 is 1.57 times steeper just past its dead band than
// above 1.2 V (the validation's A0 near 30), the MPC's feedforward inverts the measured
// characteristic. The true speed then stays within max(2 %, 0.025 V) of the 0.5 V steps of
// steps_small (0.021 V), as the requirement test (mpc_requirements_test.cpp) asks of the measured
// speed; with the dead zone alone (and the friction's size held at the config's) the disturbance
// estimate of the push is wrong once the push ends, and the overshoot is a seventh larger (0.024 V
// against 0.021 V).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {
namespace {

const std::string kDir = RIGMPC_SOURCE_DIR;

// The worst true-speed overshoot [V] of steps_small's steps between two holds of 0.5 V.
double WorstHalfVoltOvershoot(bool with_characteristic, bool learn_size = true) {
  std::vector<ConfigOverride> set;
  if (!learn_size) set.push_back(ParseConfigOverride("estimator.learn_friction_size=false"));
  const RigConfigFile rig = LoadRigConfig(kDir + "/config/rig.yaml", set);
  SimulationSetup setup = LoadSimulationSetup(rig, kDir + "/config/emulator.yaml");
  if (!with_characteristic)
    for (MotorConfig& m : setup.plant.motors) m.characteristic_positive.clear(), m.characteristic_negative.clear();
  MpcController mpc(setup.plant, ParseMpcConfig(rig.root["mpc"]));
  const SimulationRun run = Simulate(mpc, setup, LoadScenario(kDir + "/config/scenarios/steps_small.yaml"));
  EXPECT_EQ(run.loop.reason, StopReason::kScenarioEnd) << run.loop.message;
  // steps_small: 2 -> 2.5 V at 2 s, 2.5 -> 2 V at 3 s, -2 -> -2.5 V at 6.5 s, each held 1 s.
  struct Step { double t, from, to; };
  double worst = 0;
  for (const Step s : {Step{2.0, 2.0, 2.5}, Step{3.0, 2.5, 2.0}, Step{6.5, -2.0, -2.5}}) {
    const double dir = s.to > s.from ? 1.0 : -1.0;
    for (const TickRecord& r : run.records)
      if (r.t >= s.t && r.t < s.t + 0.9) worst = std::max(worst, dir * (r.y_true - s.to));
  }
  return worst;
}

TEST(StaticCharacteristicFeedforward, KeepsTheHalfVoltStepsWithinTheirBoundOnTheTrueSpeed) {
  const double with_map = WorstHalfVoltOvershoot(true);
  EXPECT_LE(with_map, 0.025);
  // Why the map is there, with the friction's size held at the config's: the size learnt from the
  // braking ticks also takes up part of what the dead zone alone gets wrong there.
  const double map_held = WorstHalfVoltOvershoot(true, false);
  const double dead_zone_only = WorstHalfVoltOvershoot(false, false);
  std::printf("half-volt steps, true-speed overshoot: %.4f V (shipped), size held: %.4f V with the map, "
              "%.4f V with the dead zone alone\n", with_map, map_held, dead_zone_only);
  EXPECT_LT(map_held, 0.9 * dead_zone_only);
  RecordProperty("with_map_V", std::to_string(with_map));
  RecordProperty("dead_zone_only_V", std::to_string(dead_zone_only));
}

}  // namespace
}  // namespace rigmpc
