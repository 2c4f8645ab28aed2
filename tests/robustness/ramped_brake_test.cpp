// A brake ramped at 1 V/s while the shaft holds 2 V, two ticks of stated delay: d's random walk
// follows the ramp a few ticks late and the held speed sags with it; d's trend
// (estimator.disturbance_trend_gain) carries d on between the corrections and takes part of that
// lag off (estimator/speed_estimator.hpp, "Ramped disturbances").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

struct RampRun {
  double mean_error_up{NAN};    // mean of (speed - r) over the last half of the ramp up [V]
  double mean_error_down{NAN};  // ... of the ramp down
  double recovery_up{NAN};      // R3's recovery of the ramp up [s]
};

RampRun RunRamp(const std::string& plant, const std::vector<std::string>& overrides) {
  const std::string scenario = "brake_profiles.yaml";  // ramps 0 -> 1 V from 1.5 s, back from 3 s
  const auto run = testing::RunFamilyPlant(plant, scenario, 2, overrides);
  RampRun out;
  if (!run) return out;
  double up = 0.0, down = 0.0;
  int n_up = 0, n_down = 0;
  for (const TickRecord& rec : run->run.records) {
    if (rec.t >= 2.0 && rec.t < 2.5) up += rec.y_true - rec.r, ++n_up;
    if (rec.t >= 3.5 && rec.t < 4.0) down += rec.y_true - rec.r, ++n_down;
  }
  out.mean_error_up = up / n_up;
  out.mean_error_down = down / n_down;
  const RunMetrics m = testing::MetricsOf(*run, scenario);
  for (const BrakeMetric& b : m.brakes)
    if (b.ramp && b.from == 0.0 && b.to == 1.0) out.recovery_up = b.recovery_s;
  return out;
}

TEST(RampedBrake, DsTrendTakesPartOfTheLagOffAndKeepsTheSpeedInTheBand) {
  // sample:36 with two more ticks of delay, stated. Measured: the held speed 0.021 V under 2 V on
  // the ramp up and 0.016 V over it on the way down without the trend (recovery 1.2 s: it leaves
  // the 0.05 V band on the noise), 0.017 and 0.011 V with it (recovery 0).
  const RampRun with = RunRamp("sample:36", {});
  const RampRun without = RunRamp("sample:36", {"estimator.disturbance_trend_gain=0"});
  std::printf("sample:36, 2 ticks stated, 1 V/s brake ramp at 2 V: speed error up %.4f / down %.4f V, recovery "
              "%.3f s with d's trend; %.4f / %.4f V, %.3f s without\n",
              with.mean_error_up, with.mean_error_down, with.recovery_up, without.mean_error_up,
              without.mean_error_down, without.recovery_up);
  EXPECT_LT(with.mean_error_up, 0.0);  // the brake pulls the speed down, d lags it
  EXPECT_LT(std::abs(with.mean_error_up), 0.9 * std::abs(without.mean_error_up));
  EXPECT_LT(std::abs(with.mean_error_down), 0.9 * std::abs(without.mean_error_down));
  EXPECT_LE(with.recovery_up, 0.15);  // R3
  EXPECT_GT(without.recovery_up, 0.15);
}

}  // namespace
}  // namespace rigmpc
