// The least-squares step fit and the step search, on synthetic data with known parameters.
#include <gtest/gtest.h>

#include <random>

#include "rigmpc/model/identify.hpp"

namespace rigmpc {
namespace {

struct Synthetic {
  std::vector<double> t, y;
};

Synthetic MakeStep(double A0, double tau, double y0, double du, double t0, double noise, std::uint64_t seed) {
  Synthetic s;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 3200; ++k) {  // 16 s at 5 ms
    const double t = 0.005 * k;
    s.t.push_back(t);
    s.y.push_back(FirstOrderStep(t, t0, du, A0, tau, y0) + noise * n(rng));
  }
  return s;
}

TEST(StepFit, RecoversExactParameters) {
  const Synthetic s = MakeStep(24.88, 1.915, 2.15, 0.13, 2.0, 0.0, 1);
  const StepFit f = FitFirstOrderStep(s.t, s.y, 2.0, 0.13);
  EXPECT_TRUE(f.converged);
  EXPECT_NEAR(f.A0, 24.88, 1e-6);
  EXPECT_NEAR(f.tau, 1.915, 1e-6);
  EXPECT_NEAR(f.y0, 2.15, 1e-8);
  EXPECT_NEAR(f.r2, 1.0, 1e-12);
}

TEST(StepFit, RecoversParametersUnderNoise) {
  // Tachometer-like noise (10 mV) and a negative step of a negative-speed model: 1 % is generous.
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Synthetic s = MakeStep(26.86, 2.09, -2.51, -0.1, 2.0, 0.01, seed);
    const StepFit f = FitFirstOrderStep(s.t, s.y, 2.0, -0.1);
    EXPECT_NEAR(f.A0, 26.86, 0.01 * 26.86) << "seed " << seed;
    EXPECT_NEAR(f.tau, 2.09, 0.01 * 2.09) << "seed " << seed;
    EXPECT_NEAR(f.y0, -2.51, 0.005) << "seed " << seed;
    EXPECT_GT(f.r2, 0.999);
    EXPECT_NEAR(f.rmse, 0.01, 0.001);  // the residual is the noise
  }
}

TEST(StepFit, StartsFarFromTheAnswer) {
  // A response that has not settled at the end of the window: the area guess of tau is poor, the
  // least-squares fit still finds it.
  const Synthetic s = MakeStep(19.51, 6.0, 2.4, 0.1, 1.0, 0.005, 7);
  const StepFit f = FitFirstOrderStep(s.t, s.y, 1.0, 0.1);
  EXPECT_NEAR(f.tau, 6.0, 0.1);
  EXPECT_NEAR(f.A0, 19.51, 0.4);
}

TEST(StepFit, RejectsBadInput) {
  const Synthetic s = MakeStep(1, 1, 0, 1, 1, 0, 1);
  EXPECT_THROW(FitFirstOrderStep(s.t, s.y, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(FitFirstOrderStep(s.t, std::span<const double>(s.y).first(10), 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(FitFirstOrderStep(s.t, s.y, 100.0, 1.0), std::invalid_argument);
}

// The report's experiment as a log: saturate, lower to the operating point, step.
IdentLog ExperimentLog(int motor, double sign, double A0, double tau, double u0, double y0, double du) {
  IdentLog log;
  for (int k = 0; k < 6000; ++k) {
    const double t = 0.005 * k;
    double u = 0, y = 0;
    if (t < 3) {
      u = 2.0;
      y = 6.5;
    } else if (t < 15) {
      u = u0;
      y = y0 + (6.5 - y0) * std::exp(-(t - 3) / 0.3);  // settled well before the step
    } else {
      u = u0 + du;
      y = FirstOrderStep(t, 15.0, du, A0, tau, y0);
    }
    log.Push(t, motor == 1 ? sign * u : 0.0, motor == 2 ? sign * u : 0.0, sign * y);
  }
  return log;
}

TEST(StepSearch, FindsTheReportsExperimentInALog) {
  const IdentLog log = ExperimentLog(2, -1.0, 26.86, 2.09, 1.1, 2.51, 0.1);
  const auto steps = IdentifySteps(log);
  ASSERT_EQ(steps.size(), 1u);  // the drop from saturation is not a small step
  const IdentifiedStep& s = steps[0];
  EXPECT_EQ(s.model.name, "G2-");
  EXPECT_EQ(s.motor, 2);
  EXPECT_NEAR(s.t_step, 15.0, 1e-9);
  EXPECT_NEAR(s.du, -0.1, 1e-12);
  EXPECT_NEAR(s.model.op_command, -1.1, 1e-12);
  EXPECT_NEAR(s.model.op_speed, -2.51, 1e-3);
  EXPECT_NEAR(s.model.A0, 26.86, 0.01);
  EXPECT_NEAR(s.model.tau, 2.09, 0.001);
  EXPECT_NEAR(s.implied_dead_zone(), 1.1 - 2.51 / 26.86, 1e-3);

  StepSearchOptions only_motor_1;
  only_motor_1.motor = 1;
  EXPECT_TRUE(IdentifySteps(log, only_motor_1).empty());
  StepSearchOptions only_positive;
  only_positive.direction = +1;
  EXPECT_TRUE(IdentifySteps(log, only_positive).empty());
}

TEST(StepSearch, IgnoresStepsWhileTheOtherMotorMoves) {
  IdentLog log = ExperimentLog(1, 1.0, 24.88, 1.915, 1.13, 2.15, 0.13);
  for (std::size_t k = 0; k < log.size(); ++k) log.u2[k] = log.t[k] > 14 ? 0.5 : 0.0;
  EXPECT_TRUE(IdentifySteps(log).empty());
}

}  // namespace
}  // namespace rigmpc
