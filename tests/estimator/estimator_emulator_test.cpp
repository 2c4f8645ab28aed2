// The estimator on the emulator, open loop with known commands (docs/estimator.md, "Measured").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "estimator_test_util.hpp"

namespace rigmpc {
namespace {

using test::RunOpenLoop;

constexpr int kBrakeTick = 400;      // 2 s of convergence from d = 0 first
constexpr int kWindow = 50;          // 0.25 s after the brake step: the shaft is still moving
constexpr double kBrake = 0.8;       // the scenarios' brake step [V]

EmulatorConfig Noiseless(EmulatorConfig ec) {
  ec.tach_noise_std = 0.0;
  ec.tach_quantum = 0.0;
  ec.position_noise_counts = 0.0;
  return ec;
}

double BrakeTime95(const EstimatorConfig& c, const EmulatorConfig& ec) {
  const PlantConfig plant = test::ShippedPlant();
  const auto tr = RunOpenLoop(plant, ec, c, 4.0, kBrake, kBrakeTick, kBrakeTick + kWindow);
  return test::Time95(tr.d_hat, tr.d_true, kBrakeTick, plant.ts);
}

// The filter is linear: its response to the step is measured without the sensor noise, and the
// noise's effect on top of it is measured as the mean over seeds.
TEST(EstimatorOnEmulator, BrakeStepReaches95PercentWithin100ms) {
  const PlantConfig plant = test::ShippedPlant();
  const EstimatorConfig c = test::ShippedEstimator();
  const EmulatorConfig ec = test::ShippedEmulator();
  const auto tr = RunOpenLoop(plant, Noiseless(ec), c, 4.0, kBrake, kBrakeTick, kBrakeTick + kWindow);
  const double effect = tr.d_true[kBrakeTick] - tr.d_true[kBrakeTick - 1];
  // The brake effect in d's units: the brake's effort through the emulator's shaft pole, over the
  // model's B1: -BrakeEffort(b) / tau_emulator / B1_model (-1.058 b with the report's numbers).
  const double B1 = CombinedModel(plant, Region::kPositive).B(0);
  const RigEmulator emu(ec, plant.ts);
  EXPECT_NEAR(effect, -emu.BrakeEffort(kBrake, tr.w[kBrakeTick]) / ec.tau_positive / B1, 0.02 * kBrake);
  const double t95 = test::Time95(tr.d_hat, tr.d_true, kBrakeTick, plant.ts);
  std::printf("brake %.1f V: effect on d %.4f V, 95 %% after %.3f s (noise-free)\n", kBrake, effect, t95);
  EXPECT_LE(t95, 0.1);

  // With the sensor noise: the mean over 20 seeds of the error.
  std::vector<double> mean_err(tr.d_hat.size(), 0.0), zero(tr.d_hat.size(), 0.0);
  constexpr int kSeeds = 20;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    EmulatorConfig e = ec;
    e.seed = static_cast<std::uint64_t>(seed);
    const auto n = RunOpenLoop(plant, e, c, 4.0, kBrake, kBrakeTick, kBrakeTick + kWindow);
    for (std::size_t k = 0; k < n.d_hat.size(); ++k) mean_err[k] += (n.d_hat[k] - n.d_true[k]) / kSeeds;
  }
  // Time95 of (mean error + d_true) against d_true.
  std::vector<double> d_mean(tr.d_true);
  for (std::size_t k = 0; k < d_mean.size(); ++k) d_mean[k] += mean_err[k];
  const double t95_noisy = test::Time95(d_mean, tr.d_true, kBrakeTick, plant.ts);
  std::printf("with noise, mean of %d seeds: 95 %% after %.3f s\n", kSeeds, t95_noisy);
  EXPECT_LE(t95_noisy, 0.1);
}

TEST(EstimatorOnEmulator, BrakeStepConvergesInBothDirections) {
  const PlantConfig plant = test::ShippedPlant();
  const EstimatorConfig c = test::ShippedEstimator();
  const EmulatorConfig ec = Noiseless(test::ShippedEmulator());
  for (double w0 : {4.0, -4.0}) {
    const auto tr = RunOpenLoop(plant, ec, c, w0, kBrake, kBrakeTick, kBrakeTick + kWindow);
    const double effect = tr.d_true[kBrakeTick] - tr.d_true[kBrakeTick - 1];
    EXPECT_NEAR(std::copysign(1.0, effect), -std::copysign(1.0, w0), 0.0) << w0;  // opposes the motion
    EXPECT_LE(test::Time95(tr.d_hat, tr.d_true, kBrakeTick, plant.ts), 0.1) << w0;
  }
}

TEST(EstimatorOnEmulator, SteadyStateSpeedErrorIsAtMostHalfTheSensorNoise) {
  const PlantConfig plant = test::ShippedPlant();
  const EstimatorConfig c = test::ShippedEstimator();
  const EmulatorConfig ec = test::ShippedEmulator();
  for (double w0 : {2.0, 4.0, -3.0}) {
    const auto tr = RunOpenLoop(plant, ec, c, w0, 0.0, -1, 1600);
    const double raw = test::Rms(tr.y, tr.w, 400, 1600);
    const double est = test::Rms(tr.w_hat, tr.w, 400, 1600);
    std::printf("speed %+.1f V: raw RMS %.5f V, estimate RMS %.5f V, ratio %.3f\n", w0, raw, est, est / raw);
    EXPECT_NEAR(raw, 0.01, 0.001);
    EXPECT_LE(est, 0.5 * raw) << w0;
  }
}

// A static inverse of the model with the disturbance estimate, u1 = u1_model(r) - d_hat, holds the
// speed with zero mean error although the emulator's drive gains are 20 % off the model's.
TEST(EstimatorOnEmulator, StaticInverseWithEstimateIsOffsetFree) {
  const PlantConfig plant = test::ShippedPlant();
  const EstimatorConfig c = test::ShippedEstimator();
  for (double scale : {0.8, 1.2}) {
    for (double r : {3.0, -2.5}) {
      EmulatorConfig ec = test::ShippedEmulator();
      for (auto& d : ec.drives) {
        d.gain_positive *= scale;
        d.gain_negative *= scale;
      }
      RigEmulator emu(ec, plant.ts);
      SpeedEstimator est(plant, c);
      emu.SetSpeed(r);
      est.Reset(emu.Measure().speed, 0.0);
      const DiscreteScalarModel& m = est.model(RegionOf(r));
      const double u_model = r * (1.0 - m.Ad) / m.Bd(0);  // the model's steady command for r
      RigCommand cmd{u_model, 0.0, 0.0, true};
      double sum = 0, sum_no_d = 0;
      int n = 0;
      // The loop settles with the shaft's own time constant (~1.8 s: the inverse is static), so
      // the mean is taken over 15-20 s.
      for (int k = 0; k < 4000; ++k) {
        emu.Step(cmd);
        est.Update(emu.Measure().speed, true, cmd.u1, cmd.u2);
        cmd.u1 = std::clamp(u_model - est.disturbance(), -2.5, 2.5);
        if (k >= 3000) {
          sum += emu.speed() - r;
          ++n;
        }
      }
      // Without the estimate, the same inverse misses by the dead zone and the gain error.
      RigEmulator open(ec, plant.ts);
      open.SetSpeed(r);
      for (int k = 0; k < 4000; ++k) {
        open.Step(RigCommand{u_model, 0.0, 0.0, true});
        if (k >= 3000) sum_no_d += open.speed() - r;
      }
      const double mean = sum / n;
      std::printf("gain x%.1f, r %+.1f V: mean error %+.5f V with d_hat (%+.3f V without)\n", scale, r, mean,
                  sum_no_d / n);
      EXPECT_LT(std::abs(mean), 0.002) << scale << " " << r;
      EXPECT_GT(std::abs(sum_no_d / n), 0.5) << scale << " " << r;
    }
  }
}

TEST(EstimatorOnEmulator, TimeVaryingGainConvergesFasterAtStartUp) {
  // From Reset with d = 0 while the dead zone makes d ~ -1 V: time until |d_hat - d_true| < 0.05 V.
  const PlantConfig plant = test::ShippedPlant();
  const EmulatorConfig ec = Noiseless(test::ShippedEmulator());
  auto settle = [&](KalmanGainMode mode) {
    EstimatorConfig c = test::ShippedEstimator();
    c.gain = mode;
    const auto tr = RunOpenLoop(plant, ec, c, 3.0, 0.0, -1, 400);
    std::size_t last_bad = 0;
    for (std::size_t k = 0; k < tr.d_hat.size(); ++k)
      if (std::abs(tr.d_hat[k] - tr.d_true[k]) > 0.05) last_bad = k + 1;
    return static_cast<double>(last_bad + 1) * plant.ts;
  };
  const double t_ss = settle(KalmanGainMode::kSteadyState);
  const double t_tv = settle(KalmanGainMode::kTimeVarying);
  std::printf("start-up d within 0.05 V: steady-state gain %.3f s, time-varying %.3f s\n", t_ss, t_tv);
  EXPECT_LT(t_tv, t_ss);
  EXPECT_LE(t_tv, 0.1);
}

TEST(EstimatorOnEmulator, TimeVaryingCovarianceTendsToTheSteadyState) {
  const PlantConfig plant = test::ShippedPlant();
  EstimatorConfig c = test::ShippedEstimator();
  EstimatorConfig tv = c;
  tv.gain = KalmanGainMode::kTimeVarying;
  SpeedEstimator a(plant, c), b(plant, tv);
  a.Reset(3.0);
  b.Reset(3.0);
  for (int k = 0; k < 4000; ++k) b.Update(3.0, true, 1.2, 0.0);
  EXPECT_NEAR(b.speed_std(), a.speed_std(), 1e-6 * a.speed_std());
  EXPECT_NEAR(b.disturbance_std(), a.disturbance_std(), 1e-6 * a.disturbance_std());
}

// Position fusion: the raw int16 counts wrap (~5-6 V for 40 s is over 32768 counts); the unwrapped angle
// follows the true one, and the measurement says whether fusion helps.
TEST(EstimatorOnEmulator, PositionFusionUnwrapsAndIsMeasured) {
  const PlantConfig plant = test::ShippedPlant();
  const EmulatorConfig ec = test::ShippedEmulator();
  EstimatorConfig fused = test::ShippedEstimator();
  fused.position.enabled = true;
  const auto tr = RunOpenLoop(plant, ec, fused, 6.0, 0.0, -1, 8000);  // 40 s
  EXPECT_GT(tr.angle.back() * ec.counts_per_volt_second, 32768.0);  // the counters wrapped
  EXPECT_NEAR(tr.angle_hat.back(), tr.angle.back(), 0.01);

  EstimatorConfig plain = test::ShippedEstimator();
  const auto a = RunOpenLoop(plant, ec, plain, 4.0, 0.0, -1, 1600);
  const auto b = RunOpenLoop(plant, ec, fused, 4.0, 0.0, -1, 1600);
  const double raw = test::Rms(a.y, a.w, 400, 1600);
  const double ratio_plain = test::Rms(a.w_hat, a.w, 400, 1600) / raw;
  const double ratio_fused = test::Rms(b.w_hat, b.w, 400, 1600) / raw;
  const double t_plain = BrakeTime95(plain, Noiseless(ec));
  const double t_fused = BrakeTime95(fused, Noiseless(ec));
  std::printf("speed noise ratio: tachometer only %.3f, fused %.3f; brake 95 %%: %.3f s vs %.3f s\n",
              ratio_plain, ratio_fused, t_plain, t_fused);
  EXPECT_LE(ratio_fused, 0.5);
  EXPECT_LE(t_fused, 0.1);
  EXPECT_LE(ratio_fused, ratio_plain * 1.02);  // never worse
}

}  // namespace
}  // namespace rigmpc
