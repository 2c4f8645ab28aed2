// The condensed MPC against independent derivations: its QP's objective against the cost of a
// forward simulation, its unconstrained first move against the LQR gain (terminal cost P makes the
// finite horizon exact), the steady-state target against the model, L1 against quadratic.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "rigmpc/model/riccati.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/mpc/condensed_mpc.hpp"

namespace rigmpc {
namespace {

MpcConfig ShippedConfig() {
  return ParseMpcConfig(LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml").root["mpc"]);
}

// The cost of the formulation's header, by simulating the model stage by stage.
double SimulatedCost(const CondensedMpc& mpc, const MpcConfig& c, Region reg, double x0, double d,
                     const std::vector<double>& r, const double v_prev[2], const Eigen::VectorXd& v,
                     double slack) {
  const DiscreteScalarModel& m = mpc.model(reg);
  double x = x0, cost = 0.0, prev[2] = {v_prev[0], v_prev[1]};
  const int N = mpc.horizon();
  for (int j = 0; j < N; ++j) {
    double t[2];
    mpc.SteadyStateTarget(reg, r[static_cast<std::size_t>(j)], d, t);
    for (int i = 0; i < 2; ++i) {
      const double vi = v(2 * j + i);
      cost += c.input_weights[static_cast<std::size_t>(i)] * std::pow(vi - t[i], 2);
      cost += c.move_weights[static_cast<std::size_t>(i)] * std::pow(vi - prev[i], 2);
      prev[i] = vi;
    }
    x = m.Ad * x + m.Bd(0) * (v(2 * j) + d) + m.Bd(1) * v(2 * j + 1);
    const double q = j == N - 1 ? mpc.terminal_weight(reg) : c.tracking_weight;
    cost += q * std::pow(x - r[static_cast<std::size_t>(j)], 2);
  }
  if (c.motor2_penalty == Motor2Penalty::kL1)
    for (int j = 0; j < N; ++j) cost += c.l1_weight * std::abs(v(2 * j + 1));
  (void)slack;
  return cost;
}

class CondensedMpcCost : public ::testing::TestWithParam<Motor2Penalty> {};

TEST_P(CondensedMpcCost, QpObjectiveEqualsSimulatedCost) {
  MpcConfig c = ShippedConfig();
  c.horizon = 12;
  c.motor2_penalty = GetParam();
  c.backend = "dense";
  CondensedMpc mpc(ReportPlantConfig(), c);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const double x0 = 5 * U(rng), d = 0.3 * U(rng);
    const Region reg = RegionOf(x0);
    mpc.Reset(x0);
    std::vector<double> r(12);
    for (double& ri : r) ri = 6 * U(rng);
    const double v_prev[2] = {U(rng), U(rng)};
    mpc.Solve(x0, d, r, v_prev);
    const QpData& qp = mpc.qp(reg);
    // Random decision vectors inside the box (p, n >= 0 for L1).
    for (int k = 0; k < 5; ++k) {
      Eigen::VectorXd z(mpc.variables());
      for (int i = 0; i < z.size(); ++i) z(i) = qp.lb(i) + (qp.ub(i) - qp.lb(i)) * 0.5 * (1 + U(rng));
      Eigen::VectorXd v(2 * mpc.horizon());
      mpc.DecisionToCommands(z, v);
      // The QP drops the constant; compare differences between two points.
      Eigen::VectorXd z2 = z;
      z2(0) = qp.lb(0) + (qp.ub(0) - qp.lb(0)) * 0.3;
      Eigen::VectorXd v2(2 * mpc.horizon());
      mpc.DecisionToCommands(z2, v2);
      const double dq = QpObjective(qp, z) - QpObjective(qp, z2);
      const double ds = SimulatedCost(mpc, c, reg, x0, d, r, v_prev, v, 0) -
                        SimulatedCost(mpc, c, reg, x0, d, r, v_prev, v2, 0);
      // The L1 split adds a tiny curvature on p and n (kSplitCurvature).
      EXPECT_NEAR(dq, ds, 1e-6 * (1 + std::abs(ds))) << "trial " << trial;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Penalties, CondensedMpcCost,
                         ::testing::Values(Motor2Penalty::kQuadratic, Motor2Penalty::kL1));

TEST(CondensedMpc, UnconstrainedFirstMoveIsTheLqrGain) {
  // With the Riccati terminal weight, no move suppression and a zero target, the finite-horizon
  // optimum's first move is the infinite-horizon LQR's u = -K x.
  MpcConfig c = ShippedConfig();
  c.move_weights = {0.0, 0.0};
  c.friction_feedforward = false;
  c.horizon = 15;
  const PlantConfig plant = ReportPlantConfig();
  CondensedMpc mpc(plant, c);
  const DiscreteScalarModel m = Discretize(CombinedModel(plant, Region::kPositive), plant.ts);
  Eigen::MatrixXd A(1, 1), B(1, 2), Q(1, 1), R = Eigen::MatrixXd::Zero(2, 2);
  A << m.Ad;
  B << m.Bd(0), m.Bd(1);
  Q << c.tracking_weight;
  R.diagonal() << c.input_weights[0], c.input_weights[1];
  const DareSolution lqr = SolveDare(A, B, Q, R);
  const double x0 = 0.01;  // small enough that nothing saturates
  mpc.Reset(x0);
  const std::vector<double> r(15, 0.0);
  const double v_prev[2] = {0, 0};
  const MpcStep& s = mpc.Solve(x0, 0.0, r, v_prev);
  ASSERT_EQ(s.qp.status, QpStatus::kSolved);
  EXPECT_NEAR(s.v[0], -lqr.K(0, 0) * x0, 1e-9);
  EXPECT_NEAR(s.v[1], -lqr.K(1, 0) * x0, 1e-9);
}

TEST(CondensedMpc, SteadyStateTargetHoldsTheSpeedWithMotor2AtItsLeast) {
  MpcConfig c = ShippedConfig();
  CondensedMpc mpc(ReportPlantConfig(), c);
  for (Region reg : {Region::kPositive, Region::kNegative}) {
    const DiscreteScalarModel& m = mpc.model(reg);
    for (double r : {-6.0, -2.0, 0.0, 3.0, 6.0}) {
      for (double d : {-0.8, 0.0, 0.5}) {
        double t[2];
        mpc.SteadyStateTarget(reg, r, d, t);
        const double x_next = m.Ad * r + m.Bd(0) * (t[0] + d) + m.Bd(1) * t[1];
        EXPECT_NEAR(x_next, r, 1e-12) << "r " << r << " d " << d;
        EXPECT_EQ(t[1], 0.0) << "motor 1 alone holds these speeds";
      }
    }
    // A brake beyond motor 1's range: motor 2 takes only the rest.
    double t[2];
    const double d = -(mpc.v_max(0) + 0.3);
    mpc.SteadyStateTarget(reg, 2.0, d, t);
    EXPECT_DOUBLE_EQ(t[0], mpc.v_max(0));
    EXPECT_GT(t[1], 0.0);
    EXPECT_NEAR(m.Ad * 2.0 + m.Bd(0) * (t[0] + d) + m.Bd(1) * t[1], 2.0, 1e-12);
  }
}

TEST(CondensedMpc, BoxHoldsAndL1KeepsMotor2AtZeroWhenMotor1Suffices) {
  MpcConfig c = ShippedConfig();
  c.motor2_penalty = Motor2Penalty::kL1;
  CondensedMpc mpc(ReportPlantConfig(), c);
  const double v_prev[2] = {0.1, 0.0};
  // Holding 3 V: motor 1 suffices, u2 is exactly zero.
  mpc.Reset(3.0);
  const std::vector<double> hold(static_cast<std::size_t>(c.horizon), 3.0);
  const MpcStep& s = mpc.Solve(3.0, 0.0, hold, v_prev);
  ASSERT_EQ(s.qp.status, QpStatus::kSolved);
  EXPECT_EQ(s.v[1], 0.0);
  // A 12 V step: motor 1 at its limit and motor 2 helping.
  mpc.Reset(-6.0);
  const std::vector<double> step(static_cast<std::size_t>(c.horizon), 6.0);
  const MpcStep& s2 = mpc.Solve(-6.0, 0.0, step, v_prev);
  ASSERT_EQ(s2.qp.status, QpStatus::kSolved);
  EXPECT_NEAR(s2.v[0], mpc.v_max(0), 1e-9);
  EXPECT_GT(s2.v[1], 0.5);
  EXPECT_LE(s2.v[1], mpc.v_max(1) + 1e-12);
}

TEST(CondensedMpc, RateLimitAndSoftLimitRowsHold) {
  MpcConfig c = ShippedConfig();
  c.rate_limit = 40.0;  // 0.2 V per tick
  c.soft_speed_limit = true;
  CondensedMpc mpc(ReportPlantConfig(), c);
  const double v_prev[2] = {0.0, 0.0};
  mpc.Reset(0.5);
  const std::vector<double> step(static_cast<std::size_t>(c.horizon), 6.4);
  const MpcStep& s = mpc.Solve(0.5, 0.0, step, v_prev);
  ASSERT_EQ(s.qp.status, QpStatus::kSolved);
  EXPECT_LE(std::abs(s.v[0] - v_prev[0]), 0.2 + 1e-9);
  EXPECT_LE(std::abs(s.v[1] - v_prev[1]), 0.2 + 1e-9);
}

TEST(CondensedMpc, RejectsUnknownBackend) {
  MpcConfig c = ShippedConfig();
  c.backend = "nonesuch";
  EXPECT_THROW(CondensedMpc(ReportPlantConfig(), c), std::invalid_argument);
}

}  // namespace
}  // namespace rigmpc
