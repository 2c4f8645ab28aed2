// A plant with less friction than the config: a d that aids the motion is read as a friction that
// much smaller (estimator/speed_estimator.hpp, "Friction size"). Read as a push instead, it puts the
// jump of the dead band's inverse where the plant has none: the loop hunts across the plant's dead
// band edge at every held speed, and at rest pushes against a friction that is not there.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "family_plant_run.hpp"
#include "rigmpc/control/metrics.hpp"

namespace rigmpc {
namespace {

// The steady RMS(y - r) over the tachometer noise, the limit-cycle measure of `rigmpc robustness`.
double RmsOverNoise(const testing::FamilyPlantRun& r, const std::string& scenario) {
  return testing::MetricsOf(r, scenario).rms_error_steady / (0.01 * r.knobs.at("noise"));
}

TEST(FrictionSize, LessFrictionThanTheConfigIsLearntAndTheLoopHoldsWithoutHunting) {
  // sample:30: 0.74 x the config's friction, all of it per drive, no delay, noise x0.61. With the
  // friction read as the config's, the 3 V holds of the 4 Hz scenarios are 1.6-1.85 x the noise
  // off the reference: the loop hunts across the plant's dead band edge.
  for (const char* scenario : {"sine_4hz_pos3.yaml", "sine_4hz_neg3.yaml"}) {
    const auto on = testing::RunFamilyPlant("sample:30", scenario);
    const auto off = testing::RunFamilyPlant("sample:30", scenario, 0, {"estimator.learn_friction_size=false"});
    ASSERT_TRUE(on && off);
    EXPECT_NEAR(on->knobs.at("friction"), 0.742, 0.001);
    EXPECT_EQ(on->knobs.at("friction_on_shaft"), 0.0);
    EXPECT_EQ(on->run.loop.reason, StopReason::kScenarioEnd);
    std::printf("sample:30 %s: rms/noise %.2f learnt (friction %.2f), %.2f as the config's\n", scenario,
                RmsOverNoise(*on, scenario), on->run.learnt.friction_size, RmsOverNoise(*off, scenario));
    EXPECT_NEAR(on->run.learnt.friction_size, 0.742, 0.06) << scenario;
    EXPECT_LT(RmsOverNoise(*on, scenario), 1.3) << scenario;
    EXPECT_GT(RmsOverNoise(*off, scenario), 1.5) << scenario;
  }
}

TEST(FrictionSize, AtRestNoPushAgainstAFrictionThatIsNotThere) {
  // steps_small ends -2.5 -> 0 V at 7.5 s. The friction's error is no push: taken as one (a d that
  // aids the backward motion, held at rest), the MPC pushes against it and the shaft creeps at
  // 0.013 V.
  const auto r = testing::RunFamilyPlant("sample:30", "steps_small.yaml");
  ASSERT_TRUE(r);
  double creep = 0.0;
  int n = 0;
  for (const TickRecord& rec : r->run.records)
    if (rec.t >= 8.0 && rec.t < 8.9) {
      creep += std::abs(rec.y_true);
      ++n;
    }
  ASSERT_GT(n, 0);
  EXPECT_LT(creep / n, 0.003);
}

// The least and the largest friction size the MPC was given over `scenario` on family plant `name`
// (NaN: no plant).
struct SizeRange {
  double least{1.0}, most{1.0};
};
SizeRange SizesOver(const std::string& name, const std::string& scenario) {
  SizeRange range;
  int not_finite = 0;
  const auto r = testing::RunFamilyPlant(name, scenario, 0, {}, [&](const ControlInput& in) {
    if (!std::isfinite(in.friction_scale)) ++not_finite;
    range.least = std::min(range.least, in.friction_scale);
    range.most = std::max(range.most, in.friction_scale);
  });
  if (!r) return {NAN, NAN};
  EXPECT_EQ(not_finite, 0) << name << " " << scenario;
  EXPECT_EQ(r->run.loop.reason, StopReason::kScenarioEnd) << name << " " << scenario;
  return range;
}
double LeastSize(const std::string& name, const std::string& scenario) { return SizesOver(name, scenario).least; }

TEST(FrictionSize, AnAccelerationsGainErrorIsNoFrictionSize) {
  // strong_fast: drives 1.2 x, 0.8 x the friction. On the 4 Hz sine around 3 V the shaft never
  // holds a speed: d aids every acceleration by the gain's error in proportion to the push; taken
  // as friction it runs the size down to the 0.25 floor within the run.
  const double least = LeastSize("corner:strong_fast", "sine_4hz_pos3.yaml");
  std::printf("strong_fast sine_4hz_pos3: least friction size %.2f\n", least);
  EXPECT_GT(least, 0.7);
}

// The 4 Hz sine around +-3 V swings motor 1's command by about 2 V, through its dead band twice a
// cycle: a band wider than the model's takes more off both crossings, which d (one constant) cannot
// give back, and the loop lags. weak_slow_delayed has 1.2 x the friction, per drive (and drives
// 12 % weaker and slower, a tick of delay, twice the noise). The delay hedge off in both arms: it
// changes the run's first approach, and with it what the size starts the sine from (shipped: -8.6
// and -3.4 deg, family R4 in tests of their own).
TEST(FrictionSize, MoreFrictionPerDriveIsLearntFromTheBrakingAndTheSineKeepsItsPhase) {
  for (const char* scenario : {"sine_4hz_pos3.yaml", "sine_4hz_neg3.yaml"}) {
    double last = NAN;
    const auto on = testing::RunFamilyPlant("corner:weak_slow_delayed", scenario, 0, {"mpc.delay_hedge_margin=0"},
                                            [&](const ControlInput& in) { last = in.friction_scale; });
    const auto off = testing::RunFamilyPlant("corner:weak_slow_delayed", scenario, 0,
                                             {"estimator.learn_friction_size=false", "mpc.delay_hedge_margin=0"});
    ASSERT_TRUE(on && off);
    EXPECT_EQ(on->knobs.at("friction"), 1.2);
    const RunMetrics m_on = testing::MetricsOf(*on, scenario), m_off = testing::MetricsOf(*off, scenario);
    ASSERT_EQ(m_on.sines.size(), 1u);
    std::printf("weak_slow_delayed %s: size %.2f, 4 Hz %.2f dB %.1f deg; as the config's %.2f dB %.1f deg\n", scenario,
                last, m_on.sines[0].gain_db, m_on.sines[0].phase_deg, m_off.sines[0].gain_db, m_off.sines[0].phase_deg);
    EXPECT_GT(last, 1.1) << scenario;
    EXPECT_LT(last, 1.35) << scenario;
    // R4's 10 deg, and more than half of what the config's size loses taken back.
    EXPECT_LT(std::abs(m_on.sines[0].phase_deg), 10.0) << scenario;
    EXPECT_LT(std::abs(m_on.sines[0].phase_deg), 0.5 * std::abs(m_off.sines[0].phase_deg)) << scenario;
    EXPECT_LT(std::abs(m_on.sines[0].gain_db), 1.0) << scenario;
    EXPECT_LT(m_off.sines[0].phase_deg, -10.0) << scenario;
  }
}

// Around 0 V the sine reverses every 25 ticks, and d lags each reversal: the braking ticks right
// after one read as weaker. Widened from them too, the size ran to its 1.5 ceiling on
// weak_slow_delayed (1.2 x the friction); from 20 ticks after a reversal on it ends near 1.3.
TEST(FrictionSize, AroundZeroTheReversalsDoNotRunTheWidthUp) {
  const SizeRange range = SizesOver("corner:weak_slow_delayed", "sine_4hz_zero.yaml");
  std::printf("weak_slow_delayed sine_4hz_zero: largest friction size %.2f\n", range.most);
  EXPECT_GT(range.most, 1.1);
  EXPECT_LT(range.most, 1.4);
}

// A friction on the shaft wider than the config's opposes the motion as a brake does: d carries it
// and the size stays; nor do the steps, the brakes or the -6 -> 6 V reversal widen the calibrated
// emulator's friction.
TEST(FrictionSize, NoWiderFrictionOnTheCalibratedEmulatorOrFromAFrictionOnTheShaft) {
  for (const char* plant : {"corner:calibrated", "corner:shaft_friction_strong", "corner:eddy_brake"})
    for (const char* scenario : {"step_m6_to_6.yaml", "steps_small.yaml", "brake_steps.yaml", "sine_4hz_pos3.yaml"}) {
      const double most = SizesOver(plant, scenario).most;
      std::printf("%s %s: largest friction size %.3f\n", plant, scenario, most);
      // In the sine the calibrated emulator brakes a little weaker than the model's braking map
      // (1.11 x the friction then: the sine's phase -0.6 deg instead of -1.5).
      const bool sine = std::string(scenario).rfind("sine", 0) == 0;
      EXPECT_LT(most, sine && std::string(plant) == "corner:calibrated" ? 1.15 : 1.05) << plant << " " << scenario;
    }
}

// The braking that ends the first approach of a run comes before the command delay is learnt: a
// braking command's effect a tick late reads as a weaker braking. sample:43 of the draw with seed 1
// (0.73 x the friction, per drive, a tick of delay): widened then, the friction went to 1.41 at
// -6 V and the hold hunted at 1.9 x the noise; the size widens only once the delay is learnt.
TEST(FrictionSize, TheBrakingThatEndsAnApproachIsNoWiderFriction) {
  SizeRange range;
  const auto r = testing::RunFamilyPlant("sample:43", "step_m6_to_6.yaml", 0, {},
                                         [&](const ControlInput& in) {
                                           range.most = std::max(range.most, in.friction_scale);
                                         }, 1);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->knobs.at("friction"), 0.728, 0.001);
  std::printf("seed 1 sample:43 step_m6_to_6: largest friction size %.3f, rms/noise %.2f\n", range.most,
              RmsOverNoise(*r, "step_m6_to_6.yaml"));
  EXPECT_LT(range.most, 1.05);
  EXPECT_LT(RmsOverNoise(*r, "step_m6_to_6.yaml"), 1.5);
}

TEST(FrictionSize, TheConfigsFrictionOrMoreKeepsTheConfigsSize) {
  // The calibrated emulator has the config's friction, high_stiction 1.3 x of it: the size never
  // falls more than a few per cent below the config's, whatever the noise of d (least: 0.967, the
  // calibrated emulator's steps_small, whose first approach the delay hedge lands softly).
  for (const char* plant : {"corner:calibrated", "corner:high_stiction"})
    for (const char* scenario : {"steps_small.yaml", "brake_steps.yaml", "sine_4hz_zero.yaml"})
      EXPECT_GT(LeastSize(plant, scenario), 0.96) << plant << " " << scenario;
}

// sample:27: 0.77 x the config's friction, all on the shaft, a tick of delay. The first pushes of
// the run (holding +2 V), learning the size from the innovation itself
// (estimator.friction_size_std), have it when the reference first steps on from there: the step
// 2 -> 2.5 V lands within 2 %, where d alone leaves it 3.7 % past. (On sample:6, all on the shaft
// too, the first landing's braking teaches the structure, and its steps do not depend on
// the first pushes.) The delay hedge off in both arms: it lands these steps within 2 % by itself.
TEST(FrictionSize, TheFirstPushesOfARunLearnASmallerFrictionBeforeTheApproachLands) {
  const std::string scenario = "steps_small.yaml";
  double least = 1.0;
  const auto on = testing::RunFamilyPlant("sample:27", scenario, 0,
                                          {"estimator.friction_size_std=0.2", "mpc.delay_hedge_margin=0"},
                                          [&](const ControlInput& in) { least = std::min(least, in.friction_scale); });
  const auto off = testing::RunFamilyPlant("sample:27", scenario, 0,
                                           {"estimator.friction_size_std=0", "mpc.delay_hedge_margin=0"});
  ASSERT_TRUE(on && off);
  EXPECT_NEAR(on->knobs.at("friction"), 0.766, 0.005);
  const RunMetrics m_on = testing::MetricsOf(*on, scenario), m_off = testing::MetricsOf(*off, scenario);
  // The first motion: 0 -> 2 V from rest, then 2 -> 2.5 V.
  for (const std::size_t i : {std::size_t{0}, std::size_t{1}}) {
    const StepMetric& a = m_on.steps.at(i);
    const StepMetric& b = m_off.steps.at(i);
    std::printf("sample:27 %+.1f -> %+.1f V: overshoot %.1f %% with the first pushes, %.1f %% without; least size %.2f\n",
                a.from, a.to, a.overshoot_pct, b.overshoot_pct, least);
    EXPECT_LE(a.overshoot_pct, b.overshoot_pct + 0.2);
  }
  EXPECT_LE(m_on.steps.at(1).overshoot_pct, 2.0);
  EXPECT_GT(m_off.steps.at(1).overshoot_pct, 2.0);
  EXPECT_LT(least, 0.9);
}

// seed 2 sample:43: 0.77 x the friction, per drive, drives 13-19 % weaker than the model. The
// steady 3 V before the sine takes the size down to about the plant's; the sine's braking, weaker
// than that size allows (the weaker drives), takes it back up from below the config's size, and the
// 4 Hz sine around 3 V keeps its phase (a width learnt only from the config's size up leaves it
// below the bound). The steady 3 V after the sine takes the size down again.
TEST(FrictionSize, ASizeRunTooLowIsTakenBackUpByTheBraking) {
  SizeRange range;
  double sine_least = 2.0, rise = 0.0;  // the rise of the size in the sine past its least so far
  const auto r = testing::RunFamilyPlant("sample:43", "sine_4hz_pos3.yaml", 0, {}, [&](const ControlInput& in) {
    range.least = std::min(range.least, in.friction_scale);
    if (in.t < 1.5 || in.t >= 4.5) return;  // the sine
    sine_least = std::min(sine_least, in.friction_scale);
    rise = std::max(rise, in.friction_scale - sine_least);
  }, 2);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->knobs.at("friction"), 0.77, 0.005);
  const RunMetrics m = testing::MetricsOf(*r, "sine_4hz_pos3.yaml");
  ASSERT_EQ(m.sines.size(), 1u);
  std::printf("seed 2 sample:43 sine_4hz_pos3: size least %.2f, in the sine from %.2f up by %.2f; "
              "4 Hz %.2f dB %.1f deg\n",
              range.least, sine_least, rise, m.sines[0].gain_db, m.sines[0].phase_deg);
  EXPECT_LT(sine_least, 0.85);
  EXPECT_GT(rise, 0.1);
  EXPECT_LT(std::abs(m.sines[0].phase_deg), 6.0);
  EXPECT_LT(std::abs(m.sines[0].gain_db), 1.0);
}

// sample:49: 0.81 x the config's friction, all on the shaft, one tick of delay the config does not
// state. The first approach of the run (0 -> 1 V) brakes and pushes at the limits before the delay
// is learnt, and each 2.5 V command step reaches the shaft a tick after the model applies it. With
// estimator.late_change_update that effect goes into the speed's variance on the tick of the change:
// d stays at zero and the speed estimate near the tachometer (|y - y_hat| 0.022 V), where without
// it d takes -0.034 V in the approach and the estimate falls 0.040 V behind (the braking ticks,
// uncertain either way, take d no further; the structure learnt from the approach's braking takes
// the rest of that error). Either way the approach rings through the delay (16 % past 1 V on the
// shaft's speed): the delay hedge is what eases the landing (DelayHedgeLoop).
TEST(LateChange, ACommandStepTakenATickLateIsNoDisturbance) {
  const std::string scenario = "steps_from_rest.yaml";
  const auto measure = [&](const std::vector<std::string>& set) {
    double least_d = 0.0, worst_gap = 0.0;
    const auto run = testing::RunFamilyPlant("sample:49", scenario, 0, set, [&](const ControlInput& in) {
      if (in.t < 0.2 || in.t > 0.5) return;  // the first approach, to 1 V at 0.2 s
      least_d = std::min(least_d, in.d_hat);
      worst_gap = std::max(worst_gap, std::abs(in.y - in.y_hat));
    });
    if (!run) {
      ADD_FAILURE() << "sample:49 not in the family";
      return std::array<double, 2>{};
    }
    const double overshoot = testing::MetricsOf(*run, scenario).steps.at(0).overshoot_pct;
    std::printf("sample:49 0 -> 1 V%s: least d %.3f V, largest |y - y_hat| %.3f V, overshoot %.1f %%\n",
                set.front().ends_with("true") ? " (late_change_update)" : "", least_d, worst_gap, overshoot);
    EXPECT_NEAR(run->knobs.at("command_delay_ticks"), 1.0, 1e-9);
    return std::array<double, 2>{least_d, worst_gap};
  };
  // The first pushes take part of the same error into the friction's size, and the delay hedge
  // lands the approach more softly: off in both arms.
  const auto off = measure({"estimator.late_change_update=false", "estimator.friction_size_std=0", "mpc.delay_hedge_margin=0"});
  const auto on = measure({"estimator.late_change_update=true", "estimator.friction_size_std=0", "mpc.delay_hedge_margin=0"});
  EXPECT_LT(off[0], -0.025);
  EXPECT_GT(on[0], -0.01);
  EXPECT_LT(on[1], 0.6 * off[1]);
}

}  // namespace
}  // namespace rigmpc
