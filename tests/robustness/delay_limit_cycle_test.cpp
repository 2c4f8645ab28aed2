// Two ticks of command delay that the config does not state, on a plant whose first approach the
// near time-optimal MPC lands two ticks late: the loop swings between the drives' limits, and the
// swing has almost no tick quiet enough for the delay learner's usual rule (a command change in a
// quiet tick). The loud innovations of that swing, tick after tick with no brake step found, are
// the delay's error: learnt from them too, the delay is found within the swing's first periods and
// the loop holds (without them the swing lasts the whole scenario: steady RMS 0.42 V).
#include <gtest/gtest.h>

#include <cstdio>
#include <optional>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

TEST(TwoUnstatedTicks, TheSwingTheDelayCausesTeachesTheDelay) {
  // sample:24: 1.19 x the friction, all on the shaft, no delay of its own; two more ticks here.
  double learnt = 0.0;
  const testing::TickWatch watch = [&](const ControlInput& in) { learnt = in.command_delay; };
  const auto r = testing::RunFamilyPlant("sample:24", "sine_4hz_pos3.yaml", 0, {}, watch, -1, std::nullopt, 2);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->knobs.at("command_delay_ticks"), 0.0);
  ASSERT_EQ(r->run.loop.reason, StopReason::kScenarioEnd);
  const RunMetrics m = testing::MetricsOf(*r, "sine_4hz_pos3.yaml");
  const double noise = 0.01 * r->knobs.at("noise");  // the calibrated tachometer's 0.01 V, scaled
  std::printf("learnt delay %.2f ticks, steady RMS %.4f V (noise %.4f V)\n", learnt, m.rms_error_steady, noise);
  EXPECT_NEAR(learnt, 2.0, 0.5);
  EXPECT_LE(m.rms_error_steady, 1.5 * noise);
  ASSERT_EQ(m.steps.size(), 1u);
  EXPECT_LT(m.steps[0].settling_s, 0.5);
}

}  // namespace
}  // namespace rigmpc
