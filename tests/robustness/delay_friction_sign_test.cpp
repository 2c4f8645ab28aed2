// A stated delay of two ticks on a sine through zero: the command the MPC writes now acts two ticks
// on, and the shaft friction it takes into the disturbance must oppose the motion of those ticks
// (the speed predicted through the delay), not the motion of the estimate now. At each reversal
// the two differ in sign for two ticks, and the friction taken the wrong way cut the crests.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "family_plant_run.hpp"
#include "rigmpc/control/metrics.hpp"

namespace rigmpc {
namespace {

TEST(StatedDelayThroughZero, TheFrictionOpposesTheMotionTheCommandMeets) {
  // sample:42: 0.88 x the friction, all on the shaft, one unstated tick (learnt) and two stated.
  const auto r = testing::RunFamilyPlant("sample:42", "sine_4hz_zero.yaml", 2);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->knobs.at("friction_on_shaft"), 1.0);
  EXPECT_EQ(r->knobs.at("command_delay_ticks"), 1.0);
  ASSERT_EQ(r->run.loop.reason, StopReason::kScenarioEnd);
  std::vector<double> t, y, ref;
  for (const TickRecord& rec : r->run.records) {
    t.push_back(rec.t);
    y.push_back(rec.y_true);
    ref.push_back(rec.r);
  }
  double gain_db = 0.0, phase_deg = 0.0;
  GainPhase(FitSinusoid(t, y, 4.0, 1.0, 3.25), FitSinusoid(t, ref, 4.0, 1.0, 3.25), gain_db, phase_deg);
  // On the true speed -0.14 dB, +4.1 deg (-3.1 deg on the tachometer, a tick later); with the
  // estimate's motion, -0.51 dB. The phase bound guards against trading one for the other.
  EXPECT_LT(std::abs(gain_db), 0.3);
  EXPECT_LT(std::abs(phase_deg), 6.0);
}

}  // namespace
}  // namespace rigmpc
