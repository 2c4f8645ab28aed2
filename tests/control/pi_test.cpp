// The report's PI (section 2): the gain margin of the discrete loop against independent
// derivations, the report's kp = 24 / 709 rad/s, anti-windup and motor sharing.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/pi.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {
namespace {

constexpr double kTs = 0.005;
constexpr double kPi = std::numbers::pi;

PiLoop G1Plus(double kp) { return {24.88, 1.915, kTs, 1.915, kp}; }

// An independent sweep: the phase of L on a dense grid, unwrapped from low frequency; the gain
// margin is 1 / |L| where the unwrapped phase is closest to -180 deg.
double SweepGainMarginDb(const PiLoop& l) {
  double best_gap = 1e9, margin = NAN, prev = std::arg(PiOpenLoop(l, 1e-3)), unwrapped = prev;
  const int n = 200000;
  for (int i = 1; i <= n; ++i) {
    const double w = kPi / kTs * i / n;
    const std::complex<double> L = PiOpenLoop(l, w);
    double a = std::arg(L), d = a - prev;
    while (d > kPi) d -= 2 * kPi;
    while (d < -kPi) d += 2 * kPi;
    unwrapped += d;
    prev = a;
    if (std::abs(unwrapped + kPi) < best_gap) {
      best_gap = std::abs(unwrapped + kPi);
      margin = -20 * std::log10(std::abs(L));
    }
  }
  return margin;
}

// Closed form: with c = 1 + h, h = Ts / (2 Ti), z0 = (1 - h) / (1 + h), p = exp(-Ts / tau), the
// characteristic polynomial (z - 1)(z - p) + kp c A0 (1 - p)(z - z0) has a root at z = -1 when
// kp c A0 (1 - p)(1 + z0) = 2 (1 + p): the critical gain; the margin of kp is kp_crit / kp.
double CriticalKp(const PiLoop& l) {
  const double p = std::exp(-l.ts / l.tau), h = l.ts / (2 * l.Ti), z0 = (1 - h) / (1 + h);
  return 2 * (1 + p) / ((1 + h) * l.A0 * (1 - p) * (1 + z0));
}

TEST(PiDesign, GainMarginMatchesFrequencySweepAndClosedForm) {
  for (double kp : {1.0, 10.0, 15.43, 24.0}) {
    const GainMargin m = DiscreteGainMargin(G1Plus(kp));
    EXPECT_NEAR(m.db, SweepGainMarginDb(G1Plus(kp)), 1e-3) << kp;
    EXPECT_NEAR(m.db, 20 * std::log10(CriticalKp(G1Plus(kp)) / kp), 1e-9) << kp;
    // The phase crosses -180 deg at the Nyquist frequency, not below it.
    EXPECT_NEAR(m.phase_crossover_rad_s, kPi / kTs, 1e-6) << kp;
  }
}

TEST(PiDesign, SixDecibelKpIsDeadbeat) {
  const double kp = KpForGainMargin(G1Plus(1.0), 6.0);
  EXPECT_NEAR(kp, CriticalKp(G1Plus(1.0)) / std::pow(10.0, 6.0 / 20.0), 1e-9);
  EXPECT_NEAR(kp, 15.43, 0.01);
  // One pole cancels the plant's (Ti = tau), the other sits at ~0: a one-tick response.
  const auto poles = PiClosedLoopPoles(G1Plus(kp));
  EXPECT_NEAR(poles[0].real(), std::exp(-kTs / 1.915), 1e-6);
  EXPECT_LT(std::abs(poles[1]), 0.01);
  // At the critical gain the pole reaches z = -1.
  const auto crit = PiClosedLoopPoles(G1Plus(CriticalKp(G1Plus(1.0))));
  EXPECT_NEAR(crit[1].real(), -1.0, 1e-9);
}

TEST(PiDesign, ReportKpCannotHold) {
  // The report's margin() reading: the continuous loop with the ZOH as a half-sample delay has
  // 33.7 dB at kp = 1, so kp = 10^(27.7/20) = 24.26 "keeps 6 dB".
  EXPECT_NEAR(ContinuousDelayGainMargin(G1Plus(1.0)).db, 27.7 + 6.0, 0.05);
  EXPECT_NEAR(ContinuousDelayGainMargin(G1Plus(24.0)).db, 6.0, 0.1);
  // On the discrete loop kp = 24 leaves 2.2 dB, a pole at -0.56 (it rings at 100 Hz) and an
  // 11 dB resonance at Nyquist.
  const GainMargin m = DiscreteGainMargin(G1Plus(24.0));
  EXPECT_NEAR(m.db, 2.16, 0.01);
  const auto poles = PiClosedLoopPoles(G1Plus(24.0));
  EXPECT_NEAR(poles[1].real(), -0.559, 0.001);
  EXPECT_NEAR(ClosedLoopPeakDb(G1Plus(24.0)), 11.0, 0.1);
  // 709 rad/s is past the 628 rad/s Nyquist frequency: |T| never falls to -3 dB below it.
  EXPECT_GT(709.0, kPi / kTs);
  EXPECT_TRUE(std::isnan(ClosedLoopBandwidth(G1Plus(24.0))));
  EXPECT_TRUE(std::isnan(ClosedLoopBandwidth(G1Plus(15.43))));
  // A slow loop has a bandwidth: at kp = 1 the loop is K / (z - 1), K = kp c A0 (1 - p), and
  // |T| = K / |e^{jwTs} - (1 - K)| = 1/sqrt(2) at cos(w Ts) = (1 + q^2 - 2 K^2) / (2 q), q = 1 - K.
  const PiLoop slow = G1Plus(1.0);
  const double p = std::exp(-kTs / 1.915), K = (1 + kTs / (2 * 1.915)) * 24.88 * (1 - p), q = 1 - K;
  EXPECT_NEAR(ClosedLoopBandwidth(slow), std::acos((1 + q * q - 2 * K * K) / (2 * q)) / kTs, 0.05);
}

TEST(PiDesign, DesignFromConfigPerRegionAndSharing) {
  const PlantConfig plant = ReportPlantConfig();
  PiConfig c;
  const PiDesign d = DesignPi(plant, c);
  EXPECT_DOUBLE_EQ(d.region[0].loop.Ti, 1.915);  // Ti = tau1+
  EXPECT_DOUBLE_EQ(d.region[1].loop.Ti, 1.85);   // Ti = tau1-
  EXPECT_NEAR(d.region[0].margin.db, 6.0, 1e-6);
  EXPECT_NEAR(d.region[1].margin.db, 6.0, 1e-6);
  const PiDesign r = DesignPi(plant, c, 24.0);
  EXPECT_DOUBLE_EQ(r.region[0].loop.kp, 24.0);
  // split designs on the motor mix and the combined pole of eq. 3.9.
  c.sharing = MotorSharing::kSplit;
  c.motor2_fraction = 0.5;
  const PiDesign s = DesignPi(plant, c);
  EXPECT_NEAR(s.region[0].loop.tau, 1.0 / 0.5552, 0.001);
  EXPECT_NEAR(s.region[0].margin.db, 6.0, 1e-6);
}

ControlInput Input(double r, double y) {
  ControlInput in;
  in.r = r;
  in.y = y;
  return in;
}

TEST(PiController, AntiWindupKeepsTheIntegratorAtTheLimit) {
  const PlantConfig plant = ReportPlantConfig();
  PiConfig c;
  c.sharing = MotorSharing::kMotor1;
  ControlLimits lim;
  PiController with("pi", DesignPi(plant, c), lim);
  c.anti_windup = false;
  PiController without("pi", DesignPi(plant, c), lim);
  with.Reset(0.0);
  without.Reset(0.0);
  // A second of a 6 V error the plant does not follow: the command saturates.
  for (int k = 0; k < 200; ++k) {
    EXPECT_DOUBLE_EQ(with.Compute(Input(6.0, 0.0)).u[0], 2.5);
    without.Compute(Input(6.0, 0.0));
  }
  // Back-calculation with Tt = Ti cancels the integration while saturated: I relaxes toward the
  // limit (2.5 V) instead of integrating 6 V of error.
  EXPECT_GT(with.integrator(), 0.0);
  EXPECT_LT(with.integrator(), 2.5);
  EXPECT_GT(without.integrator(), 40.0);  // wound up: kp Ts / Ti * 6 V * 200 ticks = 48 V
  // The error reverses: with anti-windup the command leaves the limit at once, without it stays.
  EXPECT_LT(with.Compute(Input(6.0, 6.5)).u[0], 2.5);
  EXPECT_DOUBLE_EQ(without.Compute(Input(6.0, 6.5)).u[0], 2.5);
}

TEST(PiController, MotorSharing) {
  const PlantConfig plant = ReportPlantConfig();
  ControlLimits lim;
  PiConfig c;
  c.sharing = MotorSharing::kMotor1;
  PiController m1("pi", DesignPi(plant, c), lim);
  c.sharing = MotorSharing::kOverflow;
  PiController ov("pi", DesignPi(plant, c), lim);
  c.sharing = MotorSharing::kSplit;
  c.motor2_fraction = 0.25;
  PiController sp("pi", DesignPi(plant, c), lim);
  for (PiController* p : {&m1, &ov, &sp}) p->Reset(0.0);
  // A small error: motor 1 alone in motor1 and overflow, 3:1 in split.
  ControlOutput a = m1.Compute(Input(0.05, 0.0)), b = ov.Compute(Input(0.05, 0.0)), s = sp.Compute(Input(0.05, 0.0));
  EXPECT_EQ(a.u[1], 0.0);
  EXPECT_EQ(b.u[1], 0.0);
  EXPECT_DOUBLE_EQ(a.u[0], b.u[0]);
  EXPECT_NEAR(s.u[0], 3.0 * s.u[1], 1e-12);
  // A large error: overflow adds motor 2 once motor 1 is at its limit; motor1 never does.
  a = m1.Compute(Input(1.0, 0.0));
  b = ov.Compute(Input(1.0, 0.0));
  EXPECT_EQ(a.u[1], 0.0);
  EXPECT_DOUBLE_EQ(b.u[0], 2.5);
  EXPECT_GT(b.u[1], 0.0);
}

// ---- Config errors: file:line:col: pi.key: message ----------------------------------------------

std::string ErrorOf(const std::string& pi_yaml) {
  try {
    ParsePiConfig(YamlNode::LoadString(pi_yaml, "rig.yaml")["pi"]);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kGoodPi =
    "pi:\n  gain_margin_db: 6.0\n  report_kp: 24.0\n  sharing: overflow\n  motor2_fraction: 0.5\n"
    "  tracking_ratio: 1.0\n";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

TEST(PiConfigErrors, EveryBadValueNamesFileLineColumnAndKey) {
  EXPECT_EQ(ErrorOf(kGoodPi), "");
  struct Case {
    std::string from, to, expected;
  };
  const Case cases[] = {
      {"gain_margin_db: 6.0", "gain_margin_db: 0.1", "rig.yaml:2:19: pi.gain_margin_db: must be in [0.5, 40], got 0.1"},
      {"gain_margin_db: 6.0", "gain_margin_db: x", "rig.yaml:2:19: pi.gain_margin_db: expected a number, got 'x'"},
      {"report_kp: 24.0", "report_kp: -24", "rig.yaml:3:14: pi.report_kp: must be > 0, got -24"},
      {"sharing: overflow", "sharing: both", "rig.yaml:4:12: pi.sharing: must be motor1, split or overflow, got 'both'"},
      {"motor2_fraction: 0.5", "motor2_fraction: 1.5", "rig.yaml:5:20: pi.motor2_fraction: must be in [0, 1], got 1.5"},
      {"tracking_ratio: 1.0", "tracking_ratio: 0", "rig.yaml:6:19: pi.tracking_ratio: must be in [0.001, 100], got 0"},
      {"tracking_ratio: 1.0", "tracking_rato: 1.0", "rig.yaml:6:3: pi.tracking_rato: unknown key"},
      {"  tracking_ratio: 1.0\n", "", "rig.yaml:2:3: pi: missing key 'tracking_ratio'"},
  };
  for (const Case& c : cases) {
    const std::string msg = ErrorOf(Replace(kGoodPi, c.from, c.to));
    EXPECT_EQ(msg.substr(0, c.expected.size()), c.expected) << msg;
  }
}

TEST(PiConfigErrors, ShippedConfigParses) {
  const RigConfigFile cfg = LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml");
  const PiConfig c = ParsePiConfig(cfg.root["pi"]);
  EXPECT_DOUBLE_EQ(c.gain_margin_db, 6.0);
  EXPECT_DOUBLE_EQ(c.report_kp, 24.0);
}

}  // namespace
}  // namespace rigmpc
