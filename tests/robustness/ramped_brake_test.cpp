// A brake ramped at 1 V/s while the shaft holds 2 V, two ticks of stated delay: d's random walk
// follows the ramp a few ticks late and the held speed sags with it; d's trend
// (estimator.disturbance_trend_gain) carries d on between the corrections and takes part of that
// lag off, and what it carries past the ramp's end costs nothing measurable
// (estimator/speed_estimator.hpp, "Ramped disturbances").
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
  double after_up{NAN};         // ... over the 0.4 s after the ramp up ends (d runs on past it)
  double after_down{NAN};       // ... after the ramp down
};

double MeanError(const testing::FamilyPlantRun& run, double t0, double t1) {
  double sum = 0.0;
  int n = 0;
  for (const TickRecord& rec : run.run.records)
    if (rec.t >= t0 && rec.t < t1) sum += rec.y_true - rec.r, ++n;
  return sum / n;
}

RampRun RunRamp(const std::string& plant, const std::vector<std::string>& overrides) {
  const std::string scenario = "brake_profiles.yaml";  // ramps 0 -> 1 V from 1.5 s, back from 3 s
  const auto run = testing::RunFamilyPlant(plant, scenario, 2, overrides);
  RampRun out;
  if (!run) return out;
  out.mean_error_up = MeanError(*run, 2.0, 2.5);
  out.mean_error_down = MeanError(*run, 3.5, 4.0);
  out.after_up = MeanError(*run, 2.5, 2.9);
  out.after_down = MeanError(*run, 4.0, 4.4);
  return out;
}

TEST(RampedBrake, DsTrendTakesPartOfTheLagOffAndLittleIsLeftAfterTheRamp) {
  // sample:36 with two more ticks of delay, stated. Measured: the held speed 0.021 V under 2 V on
  // the ramp up and 0.016 V over it on the way down without the trend, 0.017 and 0.014 V with it;
  // in the 0.4 s after each ramp, where d runs on by the trend, 0.025 and 0.000 V against 0.026 and
  // 0.002 V without.
  const RampRun with = RunRamp("sample:36", {});
  const RampRun without = RunRamp("sample:36", {"estimator.disturbance_trend_gain=0"});
  std::printf("sample:36, 2 ticks stated, 1 V/s brake ramp at 2 V, mean speed error [V] with / without d's trend: "
              "ramp up %.4f / %.4f, after it %.4f / %.4f, ramp down %.4f / %.4f, after it %.4f / %.4f\n",
              with.mean_error_up, without.mean_error_up, with.after_up, without.after_up, with.mean_error_down,
              without.mean_error_down, with.after_down, without.after_down);
  EXPECT_LT(with.mean_error_up, 0.0);  // the brake pulls the speed down, d lags it
  EXPECT_GT(with.mean_error_down, 0.0);
  EXPECT_LT(std::abs(with.mean_error_up), 0.9 * std::abs(without.mean_error_up));
  EXPECT_LT(std::abs(with.mean_error_down), 0.9 * std::abs(without.mean_error_down));
  EXPECT_LT(std::abs(with.after_up), std::abs(without.after_up) + 0.003);
  EXPECT_LT(std::abs(with.after_down), std::abs(without.after_down) + 0.003);
}

}  // namespace
}  // namespace rigmpc
