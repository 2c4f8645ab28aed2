// LQR and LQI gains against independent derivations (the scalar DARE in closed form, the Riccati
// recursion), the report's K, the literal reading of Ki, anti-windup and config errors.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "rigmpc/control/lqi.hpp"
#include "rigmpc/control/lqr.hpp"
#include "rigmpc/model/linear_model.hpp"

namespace rigmpc {
namespace {

DiscreteScalarModel Positive() { return Discretize(CombinedModel(ReportPlantConfig(), Region::kPositive), 0.005); }

// Scalar state, two inputs: P solves g P^2 + (1 - a^2 - q g) P - q = 0, g = sum_i b_i^2 / r_i.
double ScalarDareP(double a, double b1, double b2, double q, double r1, double r2) {
  const double g = b1 * b1 / r1 + b2 * b2 / r2;
  const double b = 1.0 - a * a - q * g;
  return (-b + std::sqrt(b * b + 4.0 * g * q)) / (2.0 * g);
}

TEST(Lqr, GainsMatchTheScalarDareClosedForm) {
  const DiscreteScalarModel m = Positive();
  EXPECT_NEAR(m.Ad, 0.99723, 1e-5);  // not the report's 1.0028 = exp(-a Ts)
  const LqrGains g = DesignLqr(m, LqrConfig{});
  const double b1 = m.Bd(0), b2 = m.Bd(1), a = m.Ad;
  const double P = ScalarDareP(a, b1, b2, 1.0, 1.0, 5.0);
  const double gP = (b1 * b1 + b2 * b2 / 5.0) * P;
  EXPECT_NEAR(g.P, P, 1e-9 * P);
  EXPECT_NEAR(g.K(0), b1 * P * a / (1.0 + gP), 1e-10);
  EXPECT_NEAR(g.K(1), b2 * P * a / (5.0 * (1.0 + gP)), 1e-10);
  EXPECT_NEAR(g.K(0), 0.8631, 1e-4);
  EXPECT_NEAR(g.K(1), 0.1525, 1e-4);
  EXPECT_NEAR(g.closed_loop_pole, a - b1 * g.K(0) - b2 * g.K(1), 1e-12);
}

TEST(Lqr, ReportGainCannotComeFromDlqr) {
  // K_i = b_i P a / (r_i (1 + g P)) grows with P, and P >= Q = 1: so K_1 >= b1 a / (1 + g).
  const DiscreteScalarModel m = Positive();
  const double g = m.Bd(0) * m.Bd(0) + m.Bd(1) * m.Bd(1) / 5.0;
  const double k1_min = m.Bd(0) * m.Ad / (1.0 + g);
  EXPECT_GT(k1_min, 0.064);
  EXPECT_LT(0.0368, k1_min);  // |report K1| is below the bound, and its sign is wrong (u = -K x)
  const LqrGains lq = DesignLqr(m, LqrConfig{});
  EXPECT_GE(lq.P, 1.0);
  // What the report's numbers do match: the feedforward N, the cheapest steady input per volt.
  EXPECT_NEAR(lq.N(0), 0.0368, 2e-4);
  EXPECT_NEAR(lq.N(1), 0.0065, 1e-4);
  EXPECT_NEAR(m.Bd.dot(lq.N), 1.0 - m.Ad, 1e-12);  // holds r on the model
}

TEST(Lqr, ControllerUsesFeedforwardAndClamps) {
  const auto gains = DesignLqr(ReportPlantConfig(), LqrConfig{});
  LqrController c("lqr", gains, ControlLimits{});
  c.Reset(3.0);
  ControlInput in;
  in.r = 3.0;
  in.y = 3.0;
  ControlOutput o = c.Compute(in);
  EXPECT_NEAR(o.u[0], gains[0].N(0) * 3.0, 1e-12);
  EXPECT_NEAR(o.u[1], gains[0].N(1) * 3.0, 1e-12);
  in.y = -3.0;  // far below: clamped, in the negative region
  in.r = 6.0;
  o = c.Compute(in);
  EXPECT_DOUBLE_EQ(o.u[0], 2.5);
}

// The augmented DARE by plain Riccati iteration.
Eigen::Matrix2d RiccatiIterationK(const DiscreteScalarModel& m, double Ki, double r2) {
  Eigen::Matrix2d A, B = Eigen::Matrix2d::Zero(), Q = Eigen::Matrix2d::Identity(), R = Eigen::Matrix2d::Zero();
  A << m.Ad, 0.0, -Ki * m.ts, 1.0;
  B.row(0) << m.Bd(0), m.Bd(1);
  R.diagonal() << 1.0, r2;
  Eigen::Matrix2d P = Q, K = Eigen::Matrix2d::Zero();
  for (int k = 0; k < 20000; ++k) {
    K = (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
    P = A.transpose() * P * (A - B * K) + Q;
  }
  return K;
}

TEST(Lqi, GainsMatchRiccatiIterationAndAreStable) {
  const DiscreteScalarModel m = Positive();
  const LqiGains g = DesignLqi(m, LqiConfig{});
  EXPECT_LT((g.K - RiccatiIterationK(m, 500.0, 20.0)).norm(), 1e-8 * g.K.norm());
  for (const auto& p : g.poles) EXPECT_LT(std::abs(p), 0.71);
  // The integrator column has the sign that makes a positive error push u up (u = -K [x; z]).
  EXPECT_LT(g.K(0, 1), 0.0);
  EXPECT_LT(g.K(1, 1), 0.0);
  // Motor 2 costs 20 times more: it gets about 1/20 * b2/b1 of motor 1's gain.
  EXPECT_NEAR(g.K(1, 0) / g.K(0, 0), m.Bd(1) / (20.0 * m.Bd(0)), 1e-9);
}

TEST(Lqi, LiteralReadingOfKiIsUnstable) {
  // K designed with Q = 1 on the unscaled integrator, the output then multiplied by 500.
  const DiscreteScalarModel m = Positive();
  LqiConfig c;
  c.Ki = 1.0;
  const LqiGains unscaled = DesignLqi(m, c);
  const auto poles = LqiClosedLoopPoles(m, unscaled.K, 500.0);
  EXPECT_GT(std::abs(poles[0]), 1.0);
  EXPECT_NEAR(std::abs(poles[0]), 1.0055, 5e-4);
  // ... about 13 Hz.
  EXPECT_NEAR(std::abs(std::arg(poles[0])) / (2 * std::numbers::pi * m.ts), 12.8, 0.3);
}

TEST(Lqi, ReferenceOnlyThroughTheIntegratorLagsAt4Hz) {
  const DiscreteScalarModel m = Positive();
  const LqiGains g = DesignLqi(m, LqiConfig{});
  const std::complex<double> t4 = LqiClosedLoopResponse(m, g.K, g.Ki, 2 * std::numbers::pi * 4.0);
  EXPECT_LT(std::arg(t4) * 180 / std::numbers::pi, -25.0);  // -33 deg on the linear model
  EXPECT_NEAR(std::abs(LqiClosedLoopResponse(m, g.K, g.Ki, 1e-4)), 1.0, 1e-6);  // no static error
}

TEST(Lqi, AntiWindupBoundsTheIntegrator) {
  const auto gains = DesignLqi(ReportPlantConfig(), LqiConfig{});
  LqiConfig c;
  LqiController with("lqi", gains, c, ControlLimits{});
  c.anti_windup = false;
  LqiController without("lqi", gains, c, ControlLimits{});
  with.Reset(0.0);
  without.Reset(0.0);
  ControlInput in;
  in.r = 6.0;
  in.y = 0.0;
  for (int k = 0; k < 400; ++k) {
    with.Compute(in);
    without.Compute(in);
  }
  EXPECT_NEAR(without.integrator(), 6.0 * 400 * 0.005, 0.05);  // the plain integral of 6 V for 2 s
  EXPECT_LT(std::abs(with.integrator()), 0.05);
  // Leaving saturation when y overshoots: at once with anti-windup.
  in.y = 6.5;
  EXPECT_LT(with.Compute(in).u[0], 2.5);
  EXPECT_DOUBLE_EQ(without.Compute(in).u[0], 2.5);
}

// ---- Config errors -----------------------------------------------------------------------------

template <typename Parse>
std::string ErrorOf(Parse parse, const std::string& yaml, const char* section) {
  try {
    parse(YamlNode::LoadString(yaml, "rig.yaml")[section]);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

struct Case {
  std::string from, to, expected;
};

TEST(LqrConfigErrors, EveryBadValueNamesFileLineColumnAndKey) {
  const std::string good = "lqr:\n  Q: 1.0\n  R: [1.0, 5.0]\n";
  EXPECT_EQ(ErrorOf(ParseLqrConfig, good, "lqr"), "");
  const Case cases[] = {
      {"Q: 1.0", "Q: 0", "rig.yaml:2:6: lqr.Q: must be > 0, got 0"},
      {"R: [1.0, 5.0]", "R: [1.0]", "rig.yaml:3:6: lqr.R: expected [r1, r2] (the diagonal of R), got 1 values"},
      {"R: [1.0, 5.0]", "R: [1.0, -5.0]", "rig.yaml:3:6: lqr.R: entries must be > 0"},
      {"R: [1.0, 5.0]", "R: [1.0, b]", "rig.yaml:3:12: lqr.R[1]: expected a number, got 'b'"},
      {"R: [1.0, 5.0]", "R: 5.0", "rig.yaml:3:6: lqr.R: expected a list"},
      {"Q: 1.0", "QQ: 1.0", "rig.yaml:2:3: lqr.QQ: unknown key"},
  };
  for (const Case& c : cases) {
    const std::string msg = ErrorOf(ParseLqrConfig, Replace(good, c.from, c.to), "lqr");
    EXPECT_EQ(msg.substr(0, c.expected.size()), c.expected) << msg;
  }
}

TEST(LqiConfigErrors, EveryBadValueNamesFileLineColumnAndKey) {
  const std::string good = "lqi:\n  Q: [1.0, 1.0]\n  R: [1.0, 20.0]\n  Ki: 500.0\n  tracking_time: 0.005\n";
  EXPECT_EQ(ErrorOf(ParseLqiConfig, good, "lqi"), "");
  const Case cases[] = {
      {"Q: [1.0, 1.0]", "Q: [1.0, 0.0]", "rig.yaml:2:6: lqi.Q: entries must be > 0"},
      {"Q: [1.0, 1.0]", "Q: [1, 1, 1]", "rig.yaml:2:6: lqi.Q: expected [q_x, q_integrator] (a diagonal), got 3 values"},
      {"R: [1.0, 20.0]", "R: [0, 20.0]", "rig.yaml:3:6: lqi.R: entries must be > 0"},
      {"Ki: 500.0", "Ki: -1", "rig.yaml:4:7: lqi.Ki: must be > 0, got -1"},
      {"tracking_time: 0.005", "tracking_time: .nan", "rig.yaml:5:18: lqi.tracking_time: must be finite"},
      {"Ki: 500.0", "ki: 500.0", "rig.yaml:4:3: lqi.ki: unknown key"},
  };
  for (const Case& c : cases) {
    const std::string msg = ErrorOf(ParseLqiConfig, Replace(good, c.from, c.to), "lqi");
    EXPECT_EQ(msg.substr(0, c.expected.size()), c.expected) << msg;
  }
}

}  // namespace
}  // namespace rigmpc
