// What makes the sparse MPC fast (docs/sparse.md) must not change its answers: the LDL'
// factorization replayed on the pattern recorded at Setup equals SuiteSparse's ldl_numeric; the
// shifted warm start gives the cold start's solution in fewer iterations; and `mpc.formulation:
// sparse` puts SparseMpc (not the condensed QP) behind the controller, while the condensed
// formulation takes the sparse solver too.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/sparse_mpc.hpp"

namespace rigmpc {
namespace {

MpcConfig Config(int horizon, Motor2Penalty penalty, double rate, bool soft) {
  MpcConfig c;
  c.horizon = horizon;
  c.formulation = MpcFormulation::kSparse;
  c.backend = "sparse";
  c.motor2_penalty = penalty;
  c.rate_limit = rate;
  c.soft_speed_limit = soft;
  return c;
}

double Reference(int k) { return (k / 80) % 2 == 0 ? 5.5 : 2.0; }  // steps between 2 and 5.5 V

TEST(SparseQpSolver, ReplayedFactorizationEqualsLdlNumeric) {
  const PlantConfig plant = ReportPlantConfig();
  // At the KKT matrices of the first iterations (well conditioned; near the solution the
  // matrix is ill-conditioned by design and the two roundings drift apart).
  for (MpcConfig c : {Config(50, Motor2Penalty::kQuadratic, 0.0, false),
                      Config(50, Motor2Penalty::kL1, 150.0, true)}) {
    for (int iterations : {1, 2, 3}) {
      c.max_iterations = iterations;
      SparseMpc mpc(plant, c);
      std::vector<double> r(50, 6.0);
      const double v_prev[2] = {0.5, 0.0};
      mpc.Reset(1.0);
      mpc.Solve(1.0, 0.3, r, v_prev);
      EXPECT_LE(mpc.solver(Region::kPositive).ReferenceFactorDifference(), 1e-12) << iterations;
    }
  }
}

TEST(SparseMpc, WarmStartGivesTheColdSolutionInFewerIterations) {
  const PlantConfig plant = ReportPlantConfig();
  for (const MpcConfig& c : {Config(100, Motor2Penalty::kQuadratic, 0.0, false),
                             Config(100, Motor2Penalty::kL1, 150.0, true)}) {
    SparseMpc warm(plant, c), cold(plant, c);
    std::vector<double> r(100);
    double x = 2.0, v_prev[2] = {0.0, 0.0};
    warm.Reset(x);
    int warm_iterations = 0, cold_iterations = 0;
    for (int k = 0; k < 300; ++k) {
      for (int i = 0; i < 100; ++i) r[static_cast<std::size_t>(i)] = Reference(k + 1 + i);
      const double d = k > 150 ? -0.4 : 0.0;
      cold.Reset(x);  // no previous iterate: a cold start every tick
      const MpcStep sc = cold.Solve(x, d, r, v_prev);
      const MpcStep sw = warm.Solve(x, d, r, v_prev);
      ASSERT_EQ(sw.qp.status, QpStatus::kSolved) << "tick " << k;
      ASSERT_EQ(sc.qp.status, QpStatus::kSolved) << "tick " << k;
      EXPECT_NEAR(sw.v[0], sc.v[0], 1e-6) << "tick " << k;
      EXPECT_NEAR(sw.v[1], sc.v[1], 1e-6) << "tick " << k;
      EXPECT_NEAR(warm.cost(), cold.cost(), 1e-8 * (1.0 + std::abs(cold.cost()))) << "tick " << k;
      warm_iterations += sw.qp.iterations;
      cold_iterations += sc.qp.iterations;
      const DiscreteScalarModel& m = warm.model(sw.region);
      x = m.Ad * x + m.Bd(0) * (sw.v[0] + d) + m.Bd(1) * sw.v[1];
      v_prev[0] = sw.v[0];
      v_prev[1] = sw.v[1];
    }
    EXPECT_LT(warm_iterations, 0.7 * cold_iterations) << warm_iterations << " vs " << cold_iterations;
  }
}

TEST(MpcController, TheFormulationPicksTheFormAndTheBackendItsSolver) {
  const PlantConfig plant = ReportPlantConfig();
  MpcConfig c = Config(20, Motor2Penalty::kQuadratic, 0.0, false);
  c.formulation = MpcFormulation::kCondensed;
  const MpcController condensed_ip(plant, c);
  ASSERT_NE(condensed_ip.mpc().condensed(), nullptr);
  EXPECT_EQ(condensed_ip.mpc().condensed()->solver(Region::kPositive).name(), "sparse");
  c.backend = "dense";
  const MpcController condensed_dense(plant, c);
  EXPECT_EQ(condensed_dense.mpc().condensed()->solver(Region::kPositive).name(), "dense");
}

TEST(MpcController, FormulationSparseRunsTheSparseMpc) {
  const PlantConfig plant = ReportPlantConfig();
  MpcConfig c = Config(20, Motor2Penalty::kQuadratic, 0.0, false);
  MpcController sparse(plant, c);
  c.formulation = MpcFormulation::kCondensed;
  c.backend = "dense";
  MpcController dense(plant, c);
  ASSERT_TRUE(sparse.mpc().is_sparse());
  ASSERT_NE(sparse.mpc().sparse(), nullptr);
  EXPECT_EQ(sparse.mpc().condensed(), nullptr);
  EXPECT_FALSE(dense.mpc().is_sparse());
  ASSERT_NE(dense.mpc().condensed(), nullptr);
  EXPECT_EQ(sparse.preview_length(), 20 + kMaxUnstatedDelayTicks);
  // The same commands tick after tick (the two forms of one MPC).
  std::vector<double> r(20);
  sparse.Reset(0.0);
  dense.Reset(0.0);
  double x = 0.0;
  for (int k = 0; k < 200; ++k) {
    for (int i = 0; i < 20; ++i) r[static_cast<std::size_t>(i)] = Reference(k + 1 + i);
    ControlInput in;
    in.k = k;
    in.y_hat = x;
    in.d_hat = 0.1;
    in.preview = r;
    const ControlOutput a = sparse.Compute(in);
    const ControlOutput b = dense.Compute(in);
    EXPECT_EQ(a.status, ControlStatus::kOk);
    EXPECT_NEAR(a.u[0], b.u[0], 1e-5) << "tick " << k;
    EXPECT_NEAR(a.u[1], b.u[1], 1e-5) << "tick " << k;
    EXPECT_EQ(sparse.v_prev()[0], sparse.last_step().v[0]);
    const double v = sparse.last_step().v[0];
    x = 0.997 * x + 0.065 * (v + 0.1);
  }
}

}  // namespace
}  // namespace rigmpc
