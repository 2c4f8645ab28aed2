// The braking that ends a step down: the drive works on the other side of its dead band and
// characteristic than the push that holds the speed, where the model's error differs. Learnt from
// the braking, d comes back into the push that follows wrong by that difference, and the speed sags
// under the target while d learns it again (docs/plant_family.md, item 12).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

TEST(BrakingRegime, AStepDownLandsWithinTheBoundWithDKeptForThePush) {
  // sample:37: motor 1 15 % weaker forward than backward, 1.06 x the friction per drive, no delay.
  // steps_small's 2.5 -> 2 V at 3 s; the MPC brakes from 2.9 s (its preview). With d learning the
  // braking, d moved 0.12 V from the push's -0.10 V and the speed sagged 0.030 V under 2 V; with the
  // braking an uncertain input, 0.08 V (the saturated ticks' step back towards zero) and 0.020 V.
  const std::string scenario = "steps_small.yaml";
  double d_before = NAN, d_move = 0.0;
  const auto run = testing::RunFamilyPlant("sample:37", scenario, 0, {}, [&](const ControlInput& in) {
    if (in.t >= 2.85 && in.t < 2.9) d_before = in.d_hat;
    if (in.t >= 2.9 && in.t < 3.1 && std::isfinite(d_before)) d_move = std::max(d_move, std::abs(in.d_hat - d_before));
  });
  ASSERT_TRUE(run);
  EXPECT_NEAR(run->knobs.at("gain_1p"), 0.85, 0.01);
  EXPECT_EQ(run->knobs.at("friction_on_shaft"), 0.0);
  EXPECT_EQ(run->knobs.at("command_delay_ticks"), 0.0);
  const RunMetrics m = testing::MetricsOf(*run, scenario);
  double overshoot_v = NAN;
  for (const StepMetric& s : m.steps)
    if (s.from == 2.5 && s.to == 2.0) overshoot_v = s.overshoot_pct / 100.0 * 0.5;
  std::printf("sample:37 2.5 -> 2 V: overshoot %.4f V, d moved %.3f V in the braking\n", overshoot_v, d_move);
  EXPECT_LT(overshoot_v, 0.025);  // the bound: max(2 %, 0.025 V)
  EXPECT_LT(d_move, 0.1);
}

}  // namespace
}  // namespace rigmpc
