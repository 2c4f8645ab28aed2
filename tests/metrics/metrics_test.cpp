// The metrics (docs/design.md, "Metrics") on synthetic signals with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "rigmpc/control/metrics.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

constexpr double kTs = 0.005;
constexpr double kPi = std::numbers::pi;

Scenario ScenarioFrom(const std::string& yaml) {
  return ParseScenario(YamlNode::LoadString(yaml, "test.yaml"), "test");
}

// Records of a run: y(t) and u(t) given as functions, r from the scenario.
template <typename Y, typename U1, typename U2>
std::vector<TickRecord> Records(const Scenario& sc, Y y, U1 u1, U2 u2) {
  std::vector<TickRecord> recs;
  for (long k = 0; k < sc.Ticks(kTs); ++k) {
    TickRecord r;
    r.t = static_cast<double>(k) * kTs;
    r.r = sc.reference.Value(r.t);
    r.y = y(r.t);
    r.u1 = u1(r.t);
    r.u2 = u2(r.t);
    r.brake = sc.brake.Value(r.t);
    recs.push_back(r);
  }
  return recs;
}

// No smoothing, no preview allowance: the plain definitions.
MetricsOptions Raw() {
  MetricsOptions o;
  o.smoothing_ticks = 1;
  o.preview_s = 0.0;
  return o;
}

TEST(Metrics, FirstOrderStepSettlingTime) {
  // y = 1 - exp(-(t - t0) / tau) enters the 2 % band at t0 + tau ln 50.
  const double tau = 0.1, t0 = 0.5;
  std::vector<double> t, y, r;
  for (int k = 0; k < 400; ++k) {
    t.push_back(k * kTs);
    y.push_back(t.back() < t0 ? 0.0 : 1.0 - std::exp(-(t.back() - t0) / tau));
    r.push_back(t.back() < t0 ? 0.0 : 1.0);
  }
  const double expected = tau * std::log(50.0);  // 0.3912 s
  const double s = SettlingTime(t, y, r, t0, 2.0, 0.02, 0.1);
  EXPECT_GE(s, expected - 1e-9);
  EXPECT_LT(s, expected + kTs + 1e-9);
  EXPECT_NEAR(OvershootPct(t, y, t0, 2.0, 0.0, 1.0), 0.0, 1e-12);
  // Not settled when the band is not held long enough before the window ends.
  EXPECT_TRUE(std::isnan(SettlingTime(t, y, r, t0, t0 + expected + 0.05, 0.02, 0.1)));
  // Already inside: 0.
  EXPECT_EQ(SettlingTime(t, y, r, 1.5, 2.0, 0.02, 0.1), 0.0);
}

TEST(Metrics, SecondOrderOvershoot) {
  // Underdamped step: overshoot exp(-pi zeta / sqrt(1 - zeta^2)), 16.3 % at zeta = 0.5.
  const double zeta = 0.5, wn = 30.0, wd = wn * std::sqrt(1 - zeta * zeta);
  std::vector<double> t, y;
  for (int k = 0; k < 400; ++k) {
    const double tt = k * kTs;
    t.push_back(tt);
    y.push_back(2.0 + 0.5 * (1.0 - std::exp(-zeta * wn * tt) *
                                       (std::cos(wd * tt) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * tt))));
  }
  const double expected = 100.0 * std::exp(-kPi * zeta / std::sqrt(1 - zeta * zeta));
  EXPECT_NEAR(OvershootPct(t, y, 0.0, 2.0, 2.0, 2.5), expected, 0.2);  // sampling misses the peak by < 0.2 %
  // A step down: the peak past the new reference, downward.
  std::vector<double> yd;
  for (double v : y) yd.push_back(4.5 - v);
  EXPECT_NEAR(OvershootPct(t, yd, 0.0, 2.0, 2.5, 2.0), expected, 0.2);
}

TEST(Metrics, SinusoidFitGainAndPhase) {
  const double f = 4.0, w = 2 * kPi * f;
  std::vector<double> t, y, r;
  for (int k = 0; k < 600; ++k) {
    t.push_back(k * kTs);
    r.push_back(3.0 + std::sin(w * t.back()));
    y.push_back(2.9 + 0.6 * std::sin(w * t.back() - 0.5));
  }
  const SinusoidFit fy = FitSinusoid(t, y, f, 0.5, 2.5);  // 8 whole periods
  const SinusoidFit fr = FitSinusoid(t, r, f, 0.5, 2.5);
  ASSERT_TRUE(fy.ok && fr.ok);
  EXPECT_NEAR(fy.offset, 2.9, 1e-9);
  EXPECT_NEAR(fy.amplitude, 0.6, 1e-9);
  double g = 0, p = 0;
  GainPhase(fy, fr, g, p);
  EXPECT_NEAR(g, 20 * std::log10(0.6), 1e-9);
  EXPECT_NEAR(p, -0.5 * 180 / kPi, 1e-7);
}

TEST(Metrics, DetectsEventsFromSegments) {
  const Scenario sc = ScenarioFrom(R"(
duration: 6.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.5, hold: 2.0}
  - {t: 1.5, ramp: {to: 3.0, rate: 10.0}}
  - {t: 2.0, hold: 3.0}
  - {t: 4.0, sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}
  - {t: 5.5, hold: 3.0}
brake:
  - {t: 0.0, hold: 0.0}
  - {t: 2.5, hold: 0.5}
  - {t: 3.0, ramp: {to: 0.0, rate: 1.0}}
)");
  const auto ev = DetectEvents(sc);
  // The step at 0.5, brake step 2.5, brake ramp 3.0, sine 4.0; the hold after the ramp continues it
  // and the hold after the sine is not a step.
  ASSERT_EQ(ev.size(), 4u);
  EXPECT_EQ(ev[0].kind, ScenarioEvent::Kind::kStep);
  EXPECT_DOUBLE_EQ(ev[0].t, 0.5);
  EXPECT_DOUBLE_EQ(ev[0].t_end, 1.5);
  EXPECT_DOUBLE_EQ(ev[0].from, 0.0);
  EXPECT_DOUBLE_EQ(ev[0].to, 2.0);
  EXPECT_EQ(ev[1].kind, ScenarioEvent::Kind::kBrake);
  EXPECT_FALSE(ev[1].ramp);
  EXPECT_DOUBLE_EQ(ev[1].r, 3.0);
  EXPECT_DOUBLE_EQ(ev[1].t_end, 3.0);
  EXPECT_TRUE(ev[2].ramp);
  EXPECT_DOUBLE_EQ(ev[2].t_end, 4.0);
  EXPECT_EQ(ev[3].kind, ScenarioEvent::Kind::kSine);
  EXPECT_DOUBLE_EQ(ev[3].t_end, 5.5);
}

TEST(Metrics, RunMetricsOnSyntheticRun) {
  const Scenario sc = ScenarioFrom(R"(
duration: 6.0
reference:
  - {t: 0.0, hold: 1.0}
  - {t: 1.0, hold: 3.0}
  - {t: 3.0, sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}
  - {t: 5.0, hold: 3.0}
brake:
  - {t: 0.0, hold: 0.0}
  - {t: 2.0, hold: 0.5}
)");
  const double tau = 0.05, w = 2 * kPi * 4.0;
  auto y = [&](double t) {
    if (t < 1.0) return 1.0;
    if (t < 2.0) return 3.0 - 2.0 * std::exp(-(t - 1.0) / tau);
    if (t < 3.0) return 3.0 - 0.4 * std::exp(-(t - 2.0) / tau);     // a brake dip of 0.4 V, recovering
    if (t < 5.0) return 3.0 + 0.5 * std::sin(w * (t - 3.0) - kPi / 4);  // -6.02 dB, -45 deg
    return 3.0;
  };
  // u1 a square wave of 0.1 V at 10 Hz (TV = 2 V/s), u2 = u1 / 3 in magnitude (share 0.25).
  auto u1 = [](double t) { return 1.2 + (std::fmod(t, 0.1) < 0.05 ? 0.05 : -0.05); };
  auto u2 = [&](double t) { return u1(t) / 3.0; };
  MetricsOptions o = Raw();
  o.step_bound = [](double from, double to, double, double) { return 0.05 * std::abs(to - from); };
  const RunMetrics m = ComputeMetrics(Records(sc, y, u1, u2), sc, o);
  ASSERT_EQ(m.steps.size(), 1u);
  EXPECT_NEAR(m.steps[0].settling_s, tau * std::log(2.0 / 0.05), kTs + 1e-9);  // band 0.05 V
  EXPECT_NEAR(m.steps[0].bound_s, 0.1, 1e-12);
  EXPECT_NEAR(m.steps[0].settling_ratio, m.steps[0].settling_s / 0.1, 1e-12);
  ASSERT_EQ(m.brakes.size(), 1u);
  EXPECT_NEAR(m.brakes[0].peak_dev, 0.4, 1e-9);
  EXPECT_NEAR(m.brakes[0].recovery_s, tau * std::log(0.4 / 0.06), kTs + 1e-9);  // band 2 % of 3 V
  ASSERT_EQ(m.sines.size(), 1u);
  EXPECT_EQ(m.sines[0].periods, 6);  // 2 s minus the 0.5 s transient: 6 whole periods
  EXPECT_NEAR(m.sines[0].gain_db, 20 * std::log10(0.5), 1e-6);
  EXPECT_NEAR(m.sines[0].phase_deg, -45.0, 1e-4);
  // Steady windows: [0.5, 1.0) and [1.5, 2.0) and [2.5, 3.0) and [5.5, 6.0): 2 s.
  EXPECT_NEAR(m.steady_s, 2.0, 2 * kTs);
  EXPECT_NEAR(m.u_tv_per_s, 2.0 * (1.0 + 1.0 / 3.0), 0.15);
  EXPECT_NEAR(m.motor2_share_steady, 0.25, 1e-3);
  EXPECT_NEAR(m.motor2_share_overall, 0.25, 1e-3);
  EXPECT_LT(m.rms_error_steady, 0.02);
  // The preview allowance ends windows before each reference change: 0.1 s less of the sine
  // (5 whole periods) and of the two steady windows that end at one.
  MetricsOptions p = o;
  p.preview_s = 0.1;
  const RunMetrics mp = ComputeMetrics(Records(sc, y, u1, u2), sc, p);
  EXPECT_EQ(mp.sines[0].periods, 5);
  EXPECT_NEAR(mp.steady_s, 1.8, 2 * kTs);
}

TEST(Metrics, UnsettledStepIsNaN) {
  const Scenario sc = ScenarioFrom("duration: 2.0\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.5, hold: 6.0}\n");
  const RunMetrics m = ComputeMetrics(Records(sc, [](double) { return 1.0; }, [](double) { return 0.0; },
                                              [](double) { return 0.0; }),
                                      sc, Raw());
  ASSERT_EQ(m.steps.size(), 1u);
  EXPECT_TRUE(std::isnan(m.steps[0].settling_s));
  EXPECT_TRUE(std::isnan(m.steps[0].bound_s));  // no bound function given
  EXPECT_EQ(m.motor2_share_overall, 0.0);
}

TEST(Metrics, SmoothingIgnoresNoiseAndGaps) {
  std::vector<double> y{1.0, NAN, 3.0, 1.0, 3.0};
  const auto s = Smooth(y, 3);
  EXPECT_DOUBLE_EQ(s[0], 1.0);
  EXPECT_DOUBLE_EQ(s[1], 2.0);
  EXPECT_NEAR(s[2], 2.0, 1e-12);
  EXPECT_NEAR(s[3], 7.0 / 3.0, 1e-12);
  EXPECT_THROW(Smooth(y, 2), std::invalid_argument);
}

TEST(Metrics, OvershootIsTheResponsesNotTheTachometersNoise) {
  // A 2 -> 2.5 V step that the shaft takes without overshoot (first order, tau 20 ms), read through a
  // tachometer with twice the calibrated noise (0.02 V). The smoothed measurement's noise alone
  // peaks past the reference by about 2.5 of its 0.009 V std in the 1.5 s window; the emulator's
  // own speed, where a run has it, has no such peaks.
  const Scenario sc = ScenarioFrom("duration: 2.0\nreference:\n  - {t: 0.0, hold: 2.0}\n  - {t: 0.5, hold: 2.5}\n");
  const auto truth = [](double t) { return t < 0.5 ? 2.0 : 2.5 - 0.5 * std::exp(-(t - 0.5) / 0.02); };
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.02);
  auto recs = Records(sc, truth, [](double) { return 0.0; }, [](double) { return 0.0; });
  for (TickRecord& rec : recs) rec.y += noise(rng);
  const MetricsOptions o;
  const double measured_v = ComputeMetrics(recs, sc, o).steps.at(0).overshoot_pct / 100.0 * 0.5;
  EXPECT_GT(measured_v, 0.015);  // noise read as overshoot (the bound is 0.025 V)
  for (TickRecord& rec : recs) rec.y_true = truth(rec.t);
  EXPECT_LT(ComputeMetrics(recs, sc, o).steps.at(0).overshoot_pct, 1e-9);
  // A real overshoot of the shaft counts whole: a 0.04 V bump 50 ms wide is 8 % of the step.
  for (TickRecord& rec : recs) rec.y_true += 0.04 * std::exp(-std::pow((rec.t - 0.7) / 0.025, 2));
  EXPECT_NEAR(ComputeMetrics(recs, sc, o).steps.at(0).overshoot_pct, 8.0, 0.05);
  // So does a landing that rings: +-0.1 V at 50 Hz (four ticks a period) for 60 ms, of which the
  // 5-tick moving average would leave 0.02 V (4 %, inside the bound).
  for (TickRecord& rec : recs) {
    rec.y_true = truth(rec.t);
    if (rec.t >= 0.7 && rec.t < 0.76) rec.y_true += 0.1 * std::sin(2.0 * std::numbers::pi * (rec.t - 0.7) / 0.02);
  }
  EXPECT_NEAR(ComputeMetrics(recs, sc, o).steps.at(0).overshoot_pct, 20.0, 0.1);
  std::vector<double> ring;
  for (const TickRecord& rec : recs) ring.push_back(rec.y_true);
  double smoothed_peak = 0.0;
  for (double v : Smooth(ring, o.smoothing_ticks)) smoothed_peak = std::max(smoothed_peak, v - 2.5);
  EXPECT_LT(smoothed_peak, 0.025);  // what the smoothed speed read
}

}  // namespace
}  // namespace rigmpc
