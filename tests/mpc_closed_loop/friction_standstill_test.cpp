// The dead-zone inverse at a standstill target (it must be smoothed near zero speed so that it
// does not chatter). With the reference at 0 and the shaft held by stiction, the MPC's effective
// command is what the disturbance estimate wanders to (a few mV to 0.2 V); the full inverse
// v + dz tanh(v / s) turns that into commands at the edge of the dead zone or across it: chatter
// across +-1 V, or a standing -1.2 V on a shaft at rest. mpc.friction_standstill_band fades the
// inverse out there.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {
namespace {

const std::string kDir = RIGMPC_SOURCE_DIR;

struct Standstill {
  double max_abs_u1{};   // [V]
  double tv_u1{};        // total variation of u1 [V]
  double max_abs_y{};    // true speed [V]
};

// steps_large ends with a hold at 0 V from 6.5 s to 8 s; from 6.9 s on the shaft is at rest.
Standstill RunToRest(double band) {
  const RigConfigFile rig = LoadRigConfig(kDir + "/config/rig.yaml");
  const SimulationSetup setup = LoadSimulationSetup(rig, kDir + "/config/emulator.yaml");
  MpcConfig cfg = ParseMpcConfig(rig.root["mpc"]);
  cfg.friction_standstill_band = band;
  MpcController mpc(setup.plant, cfg);
  const SimulationRun run = Simulate(mpc, setup, LoadScenario(kDir + "/config/scenarios/steps_large.yaml"));
  EXPECT_EQ(run.loop.reason, StopReason::kScenarioEnd) << run.loop.message;
  Standstill s;
  double prev = NAN;
  for (const TickRecord& r : run.records) {
    if (r.t < 6.9 || r.t >= 8.0) continue;
    s.max_abs_u1 = std::max(s.max_abs_u1, std::abs(r.u1));
    s.max_abs_y = std::max(s.max_abs_y, std::abs(r.y_true));
    if (std::isfinite(prev)) s.tv_u1 += std::abs(r.u1 - prev);
    prev = r.u1;
  }
  return s;
}

TEST(FrictionStandstill, WithoutTheFadeTheCommandSitsAtTheEdgeOfTheDeadZone) {
  const Standstill s = RunToRest(0.0);
  EXPECT_GT(s.max_abs_u1, 0.8);   // what this option exists for
}

TEST(FrictionStandstill, TheShippedBandKeepsTheCommandsQuietAndTheShaftAtRest) {
  const Standstill s = RunToRest(ParseMpcConfig(LoadRigConfig(kDir + "/config/rig.yaml").root["mpc"]).friction_standstill_band);
  EXPECT_LT(s.max_abs_u1, 0.5);   // well inside motor 1's 1.04 V dead zone
  EXPECT_LT(s.tv_u1, 20.0);
  EXPECT_LT(s.max_abs_y, 0.05);   // the shaft stays put
}

}  // namespace
}  // namespace rigmpc
