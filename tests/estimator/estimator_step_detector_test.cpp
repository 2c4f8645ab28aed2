// The step detector (estimator/speed_estimator.hpp, "Step detection"): a brake step on a turning
// shaft moves d by the step's size within a few ticks; noise alone, a shaft at rest and the
// transient after a breakaway are not steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "estimator_test_util.hpp"
#include "rigmpc/model/plant_family.hpp"

namespace rigmpc {
namespace {

EstimatorConfig Shipped() { return test::ShippedEstimatorWithFrictionModel(); }

EstimatorConfig Shipped(double threshold, bool covariance = true) {
  EstimatorConfig c = Shipped();
  c.change_threshold = threshold;
  c.change_covariance = covariance;
  return c;
}

// The shipped detector without its step's covariance (change_covariance false).
EstimatorConfig WithoutCovariance() { return Shipped(Shipped().change_threshold, false); }

struct BrakeRun {
  double settle_s{};     // from the brake step until d^ stays within 10 % of the step of its end
  double share_30ms{};   // d^'s change 6 ticks into the step, of the step's
  double colour_before{}, colour{};  // the detector's correlation factor before the step, at the end
  long changes_before{}; // detections before the brake step
  long changes{};        // ... and in all
  double last_change{};
  double first_change{};  // the first step detected from the brake step on
  double first_drop{};    // the true speed's change over the brake step's first tick
  double effect{};       // d^'s change over the brake step
  long settling_ticks{};   // ticks that ended with a detected step's covariance still settling
  bool settling_at_end{};
  double off_after_false{};  // before the brake: d^'s largest distance from its level kTakenBack ticks after a step
};

constexpr int kBrake = 400;  // the brake step's tick in RunBrakeStep
constexpr int kTakenBack = 10;  // ticks after a step taken where there is none

// A reading error of `e` on the tachometer's sample of tick `k` alone.
std::function<double()> OneSample(int k, double e) {
  return [k, e, tick = 0]() mutable { return tick++ == k ? e : 0.0; };
}

// At 3 V under a proportional loop on the estimate with d fed forward: 2 s steady, then a brake
// step of b V for 1 s.
// `extra`: a disturbance of the tachometer's reading on top of its own noise.
BrakeRun RunBrakeStep(const EmulatorConfig& ec, const EstimatorConfig& c, double b,
                      const std::function<double()>& extra = {}) {
  const PlantConfig plant = test::ShippedPlant();
  RigEmulator emu(ec, plant.ts);
  emu.SetSpeed(3.0);
  const double hold = test::HoldingCommand(emu, 3.0);
  SpeedEstimator est(plant, c);
  est.Reset(3.0);
  constexpr int kTicks = 600;
  std::vector<double> d_hat;
  std::vector<int> detected;  // the ticks a step was taken on
  BrakeRun out;
  RigCommand cmd{hold, 0.0, 0.0, true};
  for (int k = 0; k < kTicks; ++k) {
    if (k >= kBrake) cmd.brake = b;
    const double before = emu.speed();
    emu.Step(cmd);
    if (k == kBrake) out.first_drop = emu.speed() - before;
    const long changes = est.changes();
    est.Update(emu.Measure().speed + (extra ? extra() : 0.0), true, cmd.u1, 0.0);
    if (k >= kBrake && changes == out.changes_before && est.changes() > changes) out.first_change = est.last_change();
    if (est.changes() > changes) detected.push_back(k);
    if (est.step_settling()) ++out.settling_ticks;
    d_hat.push_back(est.disturbance());
    if (k == kBrake - 1) {
      out.changes_before = est.changes();
      out.colour_before = est.innovation_colour();
    }
    cmd.u1 = std::clamp(hold - est.disturbance() + 5.0 * (3.0 - est.speed()), -2.5, 2.5);
  }
  // Settled: d^ within 10 % of the brake's effect of where it ends (its change over the step),
  // both taken as means over a quarter second: a single sample carries d^'s noise (+-0.012 V), a
  // third of the band of a 0.3 V brake.
  constexpr int kMean = 50;
  const auto mean_before = [&](int k) {
    double sum = 0.0;
    for (int j = k - kMean; j < k; ++j) sum += d_hat[static_cast<std::size_t>(j)];
    return sum / kMean;
  };
  const double end = mean_before(kTicks);
  for (int k : detected)
    if (k + kTakenBack < (b == 0.0 ? kTicks : kBrake))
      out.off_after_false = std::max(
          out.off_after_false, std::abs(d_hat[static_cast<std::size_t>(k + kTakenBack)] - mean_before(kBrake)));
  out.effect = end - mean_before(kBrake);
  int last_bad = kBrake - 1;
  for (int k = kBrake; k < kTicks; ++k)
    if (std::abs(d_hat[static_cast<std::size_t>(k)] - end) > 0.1 * std::abs(out.effect)) last_bad = k;
  out.settle_s = (last_bad + 1 - kBrake) * plant.ts;
  out.share_30ms = (d_hat[static_cast<std::size_t>(kBrake + 5)] - mean_before(kBrake)) / out.effect;
  out.changes = est.changes();
  out.settling_at_end = est.step_settling();
  out.last_change = est.last_change();
  out.colour = est.innovation_colour();
  return out;
}

TEST(StepDetector, ABrakeStepMovesDAtOnce) {
  // The step is estimated from two to six ticks of innovations (fewer the larger the step, at the
  // tachometer's 0.01 V); the filter learns the rest (WhatAStepFoundEarlyMissedIsLearntAtOnce).
  // d's random walk alone has moved 40 % of the way after 6 ticks.
  for (double b : {0.3, 0.5, 0.8}) {
    const BrakeRun with = RunBrakeStep(test::ShippedEmulator(), Shipped(), b);
    const BrakeRun without = RunBrakeStep(test::ShippedEmulator(), Shipped(0.0), b);
    std::printf("brake step %.1f V at 3 V: d (%.3f) at %.2f of it after 30 ms and within 10 %% after %.3f s with "
                "the detector (its step %.3f); %.2f and %.3f s without\n", b, with.effect, with.share_30ms,
                with.settle_s, with.last_change, without.share_30ms, without.settle_s);
    EXPECT_EQ(with.changes_before, 0);
    EXPECT_GE(with.changes, 1);
    EXPECT_NEAR(with.share_30ms, 1.0, 0.35);
    EXPECT_LT(without.share_30ms, 0.5);
    EXPECT_LT(with.settle_s, without.settle_s);
  }
}

TEST(StepDetector, WhatAStepFoundEarlyMissedIsLearntAtOnce) {
  // Two or three ticks of a brake's onset give its size to within about half of it. With the
  // size's posterior covariance in the state's, the filter learns the remainder at the gain that
  // uncertainty calls for; without it, at d's random-walk pace (and a higher threshold, which waits
  // for more of the onset, is what kept the first size close).
  // Measured: d within 10 % after 15 and 20 ms for brakes of 0.5 and 0.8 V (their first steps 80
  // and 63 % of them), 35 and 55 ms without the covariance, 35 and 45 ms at threshold 40.
  for (double b : {0.3, 0.5, 0.8}) {
    const BrakeRun with = RunBrakeStep(test::ShippedEmulator(), Shipped(), b);
    const BrakeRun without = RunBrakeStep(test::ShippedEmulator(), WithoutCovariance(), b);
    const BrakeRun later = RunBrakeStep(test::ShippedEmulator(), Shipped(40.0, false), b);
    std::printf("brake step %.1f V: d within 10 %% after %.3f s (first step %.3f of %.3f); %.3f s without the "
                "covariance (%.3f), %.3f s at threshold 40 without it (%.3f)\n", b, with.settle_s, with.first_change,
                with.effect, without.settle_s, without.first_change, later.settle_s, later.first_change);
    EXPECT_EQ(with.changes_before, 0);
    EXPECT_GE(with.changes, 1);
    if (b == 0.3) {
      // Found from more ticks, and close (its first step 9 % large): at most a tick slower, on d's
      // noise under the higher gain (measured: 0.055 against 0.050 s).
      EXPECT_LE(with.settle_s, without.settle_s + 0.0051);
      continue;
    }
    ASSERT_LT(std::abs(with.first_change), 0.85 * std::abs(with.effect))
        << "the test is about a step found short from its first ticks";
    EXPECT_LT(with.settle_s, without.settle_s);
    EXPECT_LT(with.settle_s, later.settle_s);
    EXPECT_LT(with.settle_s, 0.03);
  }
}

TEST(StepDetector, AStepsCovarianceSettlesAtAnyRandomWalkOfD) {
  // The exact update ends once d's posterior variance is near the steady state's, whatever d's
  // random walk (the steady prediction is 1.1-1.3 x the posterior over 0.005-0.03).
  for (double q : {0.005, 0.02, 0.03}) {
    EstimatorConfig c = Shipped();
    c.disturbance_process_std = q;
    const BrakeRun run = RunBrakeStep(test::ShippedEmulator(), c, 0.8);
    std::printf("disturbance_process_std %.3f: %ld steps, %ld ticks settling\n", q, run.changes, run.settling_ticks);
    ASSERT_GE(run.changes, 1);
    EXPECT_FALSE(run.settling_at_end);
    EXPECT_LE(run.settling_ticks, 20 * run.changes);
  }
}

TEST(StepDetector, ADetectedStepIsNoCorrelationOfTheInnovations) {
  // The innovation a detected step explained is the step's, not the noise's: the tick after it
  // must not pair it with its own successor (which the step's remainder makes the same sign).
  for (double b : {0.5, 0.8}) {
    const BrakeRun run = RunBrakeStep(test::ShippedEmulator(), Shipped(), b);
    std::printf("brake step %.1f V: correlation factor %.3f before, %.3f after\n", b, run.colour_before, run.colour);
    EXPECT_GE(run.changes, 1);
    EXPECT_LT(run.colour, run.colour_before + 0.05);
  }
}

TEST(StepDetector, NoiseAloneGivesRareSteps) {
  // At the tachometer noise the filter was designed for and at twice it (the detector's variance is
  // measured), 20 noise draws of 3 s each with no brake: a step past the threshold out of the noise
  // alone is rare (measured: 1 and 4 in 60 s, of 0.35-0.7 V, most at twice the noise in the first
  // 0.2 s, before the measured variance has grown to it). How one is taken back:
  // AFalseStepIsTakenBackAtOnce.
  const EmulatorConfig noisy = ApplyKnobs(test::ShippedEmulator(), {{"noise", 2.0}});
  for (const auto& [ec, most] : {std::pair{test::ShippedEmulator(), 2L}, std::pair{noisy, 6L}}) {
    long steps = 0;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      EmulatorConfig draw = ec;
      draw.seed = seed;
      steps += RunBrakeStep(draw, Shipped(), 0.0).changes;
    }
    std::printf("noise x%.0f: %ld steps in 60 s of noise alone\n",
                ec.tach_noise_std / test::ShippedEmulator().tach_noise_std, steps);
    EXPECT_LE(steps, most);
  }
}

// A reading error of `e` on the tachometer's sample of tick `k` and 2 e on the next: the start of
// what a step of d looks like, and then none.
std::function<double()> TwoSamples(int k, double e) {
  return [k, e, tick = 0]() mutable {
    const int now = tick++;
    return now == k ? e : now == k + 1 ? 2.0 * e : 0.0;
  };
}

TEST(StepDetector, AFalseStepIsTakenBackAtOnce) {
  // Two samples low in a row on a steady shaft, by 0.04 and 0.08 V (3.4 and 6.8 std, as a brake's
  // onset): the detector takes them for a step of d. With the size's covariance the next samples,
  // which show none, take it back within a few ticks; without it d follows its random walk back.
  // Measured 50 ms later: 0.012 V off, 0.18 V without the covariance.
  constexpr int kAt = 300;
  const BrakeRun with = RunBrakeStep(test::ShippedEmulator(), Shipped(), 0.0, TwoSamples(kAt, -0.04));
  const BrakeRun without =
      RunBrakeStep(test::ShippedEmulator(), WithoutCovariance(), 0.0, TwoSamples(kAt, -0.04));
  std::printf("two low samples: %ld steps, d %.3f V off 50 ms after one (%ld steps and %.3f V without the covariance)\n",
              with.changes, with.off_after_false, without.changes, without.off_after_false);
  ASSERT_GE(with.changes, 1) << "the two samples must make a step for this test to mean anything";
  ASSERT_GE(without.changes, 1);
  EXPECT_LT(with.off_after_false, 0.05);
  EXPECT_GT(without.off_after_false, 2.0 * with.off_after_false);
}

TEST(StepDetector, CorrelatedInnovationsAreRarelyAStep) {
  // A reading error that follows itself from tick to tick (AR(1)), as a model error that the loop
  // meets over and over does: its sums over a few ticks are larger than white noise's of the same
  // variance, (1 + rho) / (1 - rho) times. A wandering one (rho 0.85, 0.03 V: three times the
  // tachometer's noise) is rarely taken for a step (AFalseStepIsTakenBackAtOnce: how one is
  // taken back); a brake step in a tachometer-sized one (rho 0.5, 0.01 V) is taken once, not twice.
  const auto ar1 = [](double rho, double sd) {
    return [rho, gen = std::mt19937(7), n = std::normal_distribution<double>(0.0, sd * std::sqrt(1.0 - rho * rho)),
            e = 0.0]() mutable { return e = rho * e + n(gen); };
  };
  const BrakeRun quiet = RunBrakeStep(test::ShippedEmulator(), Shipped(), 0.0, ar1(0.85, 0.03));
  const BrakeRun brake = RunBrakeStep(test::ShippedEmulator(), Shipped(), 0.8, ar1(0.5, 0.01));
  std::printf("correlated reading error: %ld steps in 3 s without a brake; a 0.8 V brake taken %ld times, d within "
              "10 %% after %.3f s\n", quiet.changes, brake.changes - brake.changes_before, brake.settle_s);
  EXPECT_LE(quiet.changes, 3);  // measured 2
  EXPECT_EQ(brake.changes_before, 0);
  EXPECT_EQ(brake.changes, 1);
  EXPECT_LT(brake.settle_s, 0.05);
}

TEST(StepDetector, ALoneLoudSampleLeavesTheEstimateSettled) {
  // One sample 4 std off (0.042 V at 0.0105 V of innovation std: one tick in 16,000 of the noise,
  // and far inside the outlier gate) 8 ticks before a brake step: a transient gives two loud
  // innovations in a row, a lone one is the noise's and the estimate before the step is settled.
  const BrakeRun clean = RunBrakeStep(test::ShippedEmulator(), Shipped(), 0.5);
  const BrakeRun loud = RunBrakeStep(test::ShippedEmulator(), Shipped(), 0.5, OneSample(kBrake - 8, 0.042));
  std::printf("0.5 V brake step 8 ticks after a lone 4-std sample: d at %.2f of it after 30 ms (%.2f without the "
              "sample), %ld steps\n", loud.share_30ms, clean.share_30ms, loud.changes);
  EXPECT_EQ(loud.changes_before, 0);
  EXPECT_GE(loud.changes, 1);
  EXPECT_NEAR(loud.share_30ms, clean.share_30ms, 0.1);
  EXPECT_NEAR(loud.share_30ms, 1.0, 0.35);
}

TEST(StepDetector, AStepWhoseFirstTickTheNoiseHidesIsNotTakenLarger) {
  // The brake's first tick read as no change at all (a reading error that cancels its drop): the
  // likeliest onset is then a tick late, and alone it explains the step at up to twice its size;
  // the correction weighs every onset by its likelihood ratio.
  for (double b : {0.5, 0.8}) {
    const BrakeRun clean = RunBrakeStep(test::ShippedEmulator(), Shipped(), b);
    const BrakeRun hidden = RunBrakeStep(test::ShippedEmulator(), Shipped(), b, OneSample(kBrake, -clean.first_drop));
    std::printf("%.1f V brake step, first tick hidden: first step %.3f against the effect %.3f (clean %.3f)\n", b,
                hidden.first_change, hidden.effect, clean.first_change);
    EXPECT_EQ(hidden.changes_before, 0);
    EXPECT_GT(std::abs(hidden.first_change), 0.6 * std::abs(hidden.effect));
    // The likeliest onset alone: 0.96 V for the 0.66 V of the 0.8 V brake (1.44 x); the 0.5 V brake
    // comes out right either way.
    if (b == 0.8) {
      EXPECT_LT(std::abs(hidden.first_change), 1.3 * std::abs(hidden.effect));
    }
  }
}

TEST(StepDetector, NotAtRestNorInTheStartAfterABreakaway) {
  // From rest, motor 1 at a command that breaks the shaft away slowly on a plant with 25 % less
  // friction than the model: d is off from the first motion on, which is no step.
  const EmulatorConfig light = ApplyKnobs(test::ShippedEmulator(), {{"friction", 0.75}});
  const PlantConfig plant = test::ShippedPlant();
  RigEmulator emu(light, plant.ts);
  SpeedEstimator est(plant, Shipped());
  est.Reset(0.0);
  for (int k = 0; k < 400; ++k) {
    const RigCommand cmd{k < 100 ? 0.5 : 1.3, 0.0, 0.0, true};
    emu.Step(cmd);
    est.Update(emu.Measure().speed, true, cmd.u1, 0.0);
  }
  std::printf("breakaway on a lighter plant: %.2f V after 2 s, %ld steps detected\n", emu.speed(), est.changes());
  EXPECT_GT(emu.speed(), 1.0);
  EXPECT_EQ(est.changes(), 0);
}

TEST(StepDetector, NotWhereTheCommandMovesInsideTheModelsDeadBand) {
  // Friction all on the shaft: the drives have no dead band, the model has one per drive. A dip of
  // motor 1's command that stays inside the model's band moves the model's prediction by nothing
  // and the shaft by as much as outside it. That is the command's effect mispredicted, not a step
  // of d, however steady the shaft was before it.
  const EmulatorConfig shaft = ApplyKnobs(test::ShippedEmulator(), {{"friction_on_shaft", 1.0}});
  const PlantConfig plant = test::ShippedPlant();
  RigEmulator emu(shaft, plant.ts);
  constexpr double kSpeed = 2.0, kDip = 0.9;
  emu.SetSpeed(kSpeed);
  const double hold = test::HoldingCommand(emu, kSpeed);
  SpeedEstimator est(plant, Shipped());
  est.Reset(kSpeed);
  constexpr int kDipStart = 400, kDipTicks = 3;
  long before = 0;
  double lowest = kSpeed;
  RigCommand cmd{hold, 0.0, 0.0, true};
  for (int k = 0; k < 600; ++k) {
    if (k >= kDipStart && k < kDipStart + kDipTicks) cmd.u1 -= kDip;
    emu.Step(cmd);
    if (k == kDipStart - 1) before = est.changes();
    if (k >= kDipStart) lowest = std::min(lowest, emu.speed());
    est.Update(emu.Measure().speed, true, cmd.u1, 0.0);
    cmd.u1 = std::clamp(hold - est.disturbance() + 5.0 * (kSpeed - est.speed()), -2.5, 2.5);
  }
  std::printf("dip inside the model's band: shaft down to %.3f V, %ld steps before, %ld after\n", lowest, before,
              est.changes() - before);
  EXPECT_LT(lowest, kSpeed - 0.05);  // the dip moves the shaft well beyond the noise
  EXPECT_EQ(est.changes(), before);
}

}  // namespace
}  // namespace rigmpc
