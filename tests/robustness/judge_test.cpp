// The robustness verdicts against the requirement bounds (harness/robustness.hpp: Judge, Summarize).
#include <gtest/gtest.h>

#include <cmath>

#include "rigmpc/harness/robustness.hpp"

namespace rigmpc {
namespace {

RobustnessRun MakeRun(double settling, double overshoot_pct, double step, double rms, double recovery, double gain_db,
                  double phase_deg, double m2) {
  RobustnessRun r;
  r.metrics.steps.push_back({0.0, 0.0, step, settling, overshoot_pct, NAN, NAN});
  r.metrics.brakes.push_back({0.0, 0.0, 0.5, 3.0, false, recovery, 0.1});
  r.metrics.sines.push_back({0.0, 3.0, 1.0, 4.0, gain_db, phase_deg, 3});
  r.metrics.rms_error_steady = rms;
  r.metrics.motor2_share_headroom = m2;
  return r;
}

RobustnessVerdict JudgeOne(const RobustnessRun& run) {
  EmulatorConfig e;
  e.tach_noise_std = 0.01;
  e.tach_quantum = 0.0;
  return Judge(0, "mpc", e, {&run});
}

TEST(RobustnessJudge, EachRequirementAtItsBound) {
  const RobustnessVerdict ok = JudgeOne(MakeRun(0.49, 1.9, 2.0, 0.0149, 0.15, -0.99, 9.9, 0.004));
  for (const std::string& r : RequirementNames()) EXPECT_TRUE(ok.pass.at(r)) << r;
  EXPECT_FALSE(JudgeOne(MakeRun(0.50, 1, 2, 0.01, 0.1, 0, 0, 0)).pass.at("R1"));
  EXPECT_FALSE(JudgeOne(MakeRun(NAN, 1, 2, 0.01, 0.1, 0, 0, 0)).pass.at("R1"));  // did not settle
  EXPECT_TRUE(std::isinf(JudgeOne(MakeRun(NAN, 1, 2, 0.01, 0.1, 0, 0, 0)).metrics.at("settling_s")));
  // Overshoot: 2 % of the step or 0.025 V, whichever is larger (4 % of a 0.5 V step is 0.02 V).
  EXPECT_TRUE(JudgeOne(MakeRun(0.1, 4.0, 0.5, 0.01, 0.1, 0, 0, 0)).pass.at("overshoot"));
  EXPECT_FALSE(JudgeOne(MakeRun(0.1, 2.5, 2.0, 0.01, 0.1, 0, 0, 0)).pass.at("overshoot"));
  EXPECT_FALSE(JudgeOne(MakeRun(0.1, 1, 2, 0.0151, 0.1, 0, 0, 0)).pass.at("no_limit_cycle"));
  EXPECT_NEAR(JudgeOne(MakeRun(0.1, 1, 2, 0.02, 0.1, 0, 0, 0)).metrics.at("rms_noise"), 2.0, 1e-12);
  EXPECT_FALSE(JudgeOne(MakeRun(0.1, 1, 2, 0.01, 0.151, 0, 0, 0)).pass.at("R3"));
  EXPECT_FALSE(JudgeOne(MakeRun(0.1, 1, 2, 0.01, NAN, 0, 0, 0)).pass.at("R3"));  // did not recover
  EXPECT_FALSE(JudgeOne(MakeRun(0.1, 1, 2, 0.01, 0.1, 1.01, 0, 0)).pass.at("R4"));
  EXPECT_FALSE(JudgeOne(MakeRun(0.1, 1, 2, 0.01, 0.1, 0, -10.1, 0)).pass.at("R4"));
  EXPECT_FALSE(JudgeOne(MakeRun(0.1, 1, 2, 0.01, 0.1, 0, 0, 0.006)).pass.at("R5"));
}

TEST(RobustnessJudge, TheWorstRunOfAPlantDecidesAndASafeStopFailsAll) {
  RobustnessRun a = MakeRun(0.2, 1, 2, 0.01, 0.1, -0.5, 3, 0), b = MakeRun(0.45, 1, 2, 0.012, 0.12, 0.8, -7, 0);
  EmulatorConfig e;
  e.tach_quantum = 0.0;
  const RobustnessVerdict v = Judge(0, "mpc", e, {&a, &b});
  EXPECT_DOUBLE_EQ(v.metrics.at("settling_s"), 0.45);
  EXPECT_DOUBLE_EQ(v.metrics.at("gain_db"), 0.8);
  EXPECT_DOUBLE_EQ(v.metrics.at("phase_deg"), -7);
  b.stop = StopReason::kOverspeed;
  const RobustnessVerdict stopped = Judge(0, "mpc", e, {&a, &b});
  EXPECT_EQ(stopped.stop, "overspeed");
  for (const std::string& r : RequirementNames()) EXPECT_FALSE(stopped.pass.at(r)) << r;
}

TEST(RobustnessJudge, SummaryRatesAndMedians) {
  RobustnessResult result;
  EmulatorConfig e;
  e.tach_quantum = 0.0;
  for (double s : {0.1, 0.2, 0.6}) {
    result.runs.push_back(MakeRun(s, 1, 2, 0.01, 0.1, 0, 0, 0));
    result.verdicts.push_back(Judge(result.verdicts.size(), "mpc", e, {&result.runs.back()}));
  }
  const auto summary = Summarize(result);
  EXPECT_NEAR(summary.at("mpc").pass_rate.at("R1"), 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(summary.at("mpc").median.at("settling_s"), 0.2);
  EXPECT_DOUBLE_EQ(summary.at("mpc").worst.at("settling_s"), 0.6);
}

}  // namespace
}  // namespace rigmpc
