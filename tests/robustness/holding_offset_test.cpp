// A held speed on plants whose holding command lies inside the model's dead band (less friction
// than the config, part of it on the shaft): the friction model's inverse must deliver there what
// the MPC asks for, or the loop holds the speed off its reference by that error over the loop gain.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

// The mean of the true speed's error over the hold before the sine (the hold is 0.2-1.5 s; the
// mean is taken over 0.7-1.4 s). `friction` and `on_shaft`: the plant's knobs, checked, so that a
// family file drawn otherwise fails here rather than testing another plant.
double HoldingOffset(const std::string& plant, const std::string& scenario, double friction, double on_shaft) {
  const auto r = testing::RunFamilyPlant(plant, scenario);
  if (!r) return NAN;
  EXPECT_NEAR(r->knobs.at("friction"), friction, 0.01) << plant;
  EXPECT_EQ(r->knobs.at("friction_on_shaft"), on_shaft) << plant;
  EXPECT_EQ(r->run.loop.reason, StopReason::kScenarioEnd) << scenario;
  double sum = 0.0;
  int n = 0;
  for (const TickRecord& rec : r->run.records)
    if (rec.t >= 0.7 && rec.t < 1.4) {
      sum += rec.y_true - rec.r;
      ++n;
    }
  return n > 0 ? sum / n : NAN;
}

TEST(HoldingInsideTheDeadBand, TheLoopHoldsItsReference) {
  // sample:16: 0.74 x the config's friction, half of it on the shaft, no delay; tachometer noise
  // 0.0068 V. A smoothed inverse inside the band would hold 3 V 0.009 V high.
  for (const char* scenario : {"sine_4hz_pos3.yaml", "sine_4hz_neg3.yaml"})
    EXPECT_LT(std::abs(HoldingOffset("sample:16", scenario, 0.74, 0.5)), 0.003) << scenario;
}

TEST(HoldingInsideTheDeadBand, TheBlendOfAMeasuredCharacteristicIsInvertedWhereTheLoopHolds) {
  // sample:8: half of 0.93 x the friction on the shaft, f learnt near 0.5, motor 1 holding 3 V at
  // 1.18 V, just past the model's dead zone, where the characteristic's slope is not 1. Inverted
  // with the drive map's offset, the blend would deliver 0.04 V more than asked, 3 V 0.006 V high.
  EXPECT_LT(std::abs(HoldingOffset("sample:8", "sine_4hz_pos3.yaml", 0.93, 0.5)), 0.002);
}

}  // namespace
}  // namespace rigmpc
