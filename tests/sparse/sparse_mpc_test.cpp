// The sparse MPC (sparse_mpc.hpp) and its SuiteSparse interior point (qp_sparse.hpp) against the
// condensed MPC solved by the dense active-set and the Ipopt backends: the same optimal first
// input and MPC cost (1e-6) on a closed-loop-like sequence and on random ticks, for each variant of
// the formulation (quadratic or L1 motor 2, rate limits, soft speed limits); the KKT conditions
// of the sparse QP; Solve() without allocation; the factor's size linear in N.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "../qp/alloc_counter.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/condensed_mpc.hpp"
#include "rigmpc/mpc/qp_kkt.hpp"
#include "rigmpc/mpc/sparse_mpc.hpp"

namespace rigmpc {
namespace {

constexpr double kCostTolerance = 1e-6;   // relative: |J_a - J_b| <= tol (1 + |J|)
constexpr double kInputTolerance = 1e-5;  // first input [V]
constexpr double kKktTolerance = 1e-8;

struct Variant {
  std::string name;
  Motor2Penalty penalty{Motor2Penalty::kQuadratic};
  double rate_limit{0.0};
  bool soft{false};
};

MpcConfig ConfigOf(const Variant& v, int horizon, const std::string& backend) {
  MpcConfig c;  // the defaults are the shipped config/rig.yaml values
  c.horizon = horizon;
  c.backend = backend;
  c.motor2_penalty = v.penalty;
  c.rate_limit = v.rate_limit;
  c.soft_speed_limit = v.soft;
  return c;
}

QpData ToDense(const SparseQpData& s) {
  QpData d;
  d.H = Eigen::MatrixXd(s.H);
  d.H = 0.5 * (d.H + d.H.transpose());
  d.g = s.g;
  d.lb = s.lb;
  d.ub = s.ub;
  d.A = Eigen::MatrixXd(s.A);
  d.lbA = s.lbA;
  d.ubA = s.ubA;
  return d;
}

// One tick's inputs.
struct Tick {
  double x0{}, d{};
  std::vector<double> r;
  double v_prev[2]{};
};

class SparseMpcAgreement : public ::testing::TestWithParam<Variant> {
 protected:
  static constexpr int kN = 20;
  // Solves one tick with the sparse MPC and the condensed MPC on each reference backend and
  // compares the first input and the MPC cost; checks the sparse QP's KKT conditions.
  void Compare(SparseMpc& sparse, std::vector<CondensedMpc*>& condensed, const Tick& t) {
    const MpcStep s = sparse.Solve(t.x0, t.d, t.r, t.v_prev);
    ASSERT_EQ(s.qp.status, QpStatus::kSolved) << ToString(s.qp.status);
    ASSERT_FALSE(s.fallback);
    const Region reg = s.region;
    const QpKkt kkt = CheckKkt(ToDense(sparse.qp(reg)), sparse.solver(reg).solution(),
                               sparse.solver(reg).multipliers());
    EXPECT_LE(kkt.max(), kKktTolerance) << "stat " << kkt.stationarity << " primal " << kkt.primal
                                        << " comp " << kkt.complementarity << " sign " << kkt.dual_sign;
    EXPECT_NEAR(sparse.Cost(sparse.solver(reg).solution()), sparse.cost(), 1e-9 * (1 + std::abs(sparse.cost())));
    for (CondensedMpc* c : condensed) {
      SCOPED_TRACE(std::string(c->solver(reg).name()));
      const MpcStep cs = c->Solve(t.x0, t.d, t.r, t.v_prev);
      ASSERT_EQ(cs.qp.status, QpStatus::kSolved);
      ASSERT_EQ(cs.region, reg);
      EXPECT_NEAR(cs.v[0], s.v[0], kInputTolerance);
      EXPECT_NEAR(cs.v[1], s.v[1], kInputTolerance);
      Eigen::VectorXd v(2 * kN), w;
      c->DecisionToCommands(c->solver(reg).solution(), v);
      sparse.LiftCommands(v, w);
      const double jc = sparse.Cost(w);
      EXPECT_NEAR(jc, sparse.cost(), kCostTolerance * (1.0 + std::abs(jc)));
    }
  }
};

TEST_P(SparseMpcAgreement, ClosedLoopSequence) {
  const PlantConfig plant = ReportPlantConfig();
  SparseMpc sparse(plant, ConfigOf(GetParam(), kN, "sparse"));
  CondensedMpc dense(plant, ConfigOf(GetParam(), kN, "dense"));
  CondensedMpc ipopt(plant, ConfigOf(GetParam(), kN, "ipopt"));
  std::vector<CondensedMpc*> all{&dense, &ipopt};
  std::vector<CondensedMpc*> dense_only{&dense};
  // The linear model in closed loop with the sparse MPC: steps 0 -> 6 -> -6 -> 2, a 4 Hz sine,
  // a brake step; the disturbance estimate is the true brake.
  Tick t;
  t.r.resize(kN);
  double x = 0.0;
  sparse.Reset(x);
  dense.Reset(x);
  ipopt.Reset(x);
  const int ticks = 600;
  for (int k = 0; k < ticks; ++k) {
    for (int i = 0; i < kN; ++i) {
      const double time = (k + 1 + i) * plant.ts;
      double r = time < 0.1 ? 0.0 : time < 0.8 ? 6.0 : time < 1.5 ? -6.0 : time < 2.2 ? 2.0 : 0.0;
      if (time >= 2.2) r = 3.0 + std::sin(2 * M_PI * 4.0 * time);
      t.r[static_cast<std::size_t>(i)] = r;
    }
    t.x0 = x;
    t.d = k * plant.ts > 1.9 ? -0.6 : 0.0;
    // Ipopt on every 10th tick (it is slow); the others every tick.
    Compare(sparse, k % 10 == 0 ? all : dense_only, t);
    if (HasFatalFailure()) return;
    const DiscreteScalarModel& m = sparse.model(sparse.region());
    const MpcStep& s = sparse.Solve(t.x0, t.d, t.r, t.v_prev);
    x = m.Ad * x + m.Bd(0) * (s.v[0] + t.d) + m.Bd(1) * s.v[1];
    t.v_prev[0] = s.v[0];
    t.v_prev[1] = s.v[1];
  }
}

TEST_P(SparseMpcAgreement, RandomTicks) {
  const PlantConfig plant = ReportPlantConfig();
  SparseMpc sparse(plant, ConfigOf(GetParam(), kN, "sparse"));
  CondensedMpc dense(plant, ConfigOf(GetParam(), kN, "dense"));
  CondensedMpc ipopt(plant, ConfigOf(GetParam(), kN, "ipopt"));
  std::vector<CondensedMpc*> all{&dense, &ipopt};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Tick t;
  t.r.resize(kN);
  for (int trial = 0; trial < 60; ++trial) {
    t.x0 = 6.5 * U(rng);
    t.d = 0.8 * U(rng);
    t.v_prev[0] = 2.0 * U(rng);
    t.v_prev[1] = 2.0 * U(rng);
    const double r0 = 6.8 * U(rng), r1 = 6.8 * U(rng);
    const int jump = static_cast<int>(std::abs(U(rng)) * kN);
    for (int i = 0; i < kN; ++i) t.r[static_cast<std::size_t>(i)] = i < jump ? r0 : r1;
    sparse.Reset(t.x0);
    dense.Reset(t.x0);
    ipopt.Reset(t.x0);
    SCOPED_TRACE("trial " + std::to_string(trial));
    Compare(sparse, all, t);
    if (HasFatalFailure()) return;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Variants, SparseMpcAgreement,
    ::testing::Values(Variant{"quadratic", Motor2Penalty::kQuadratic, 0.0, false},
                      Variant{"l1", Motor2Penalty::kL1, 0.0, false},
                      Variant{"rate_soft", Motor2Penalty::kQuadratic, 150.0, true},
                      Variant{"l1_rate_soft", Motor2Penalty::kL1, 150.0, true}),
    [](const ::testing::TestParamInfo<Variant>& p) { return p.param.name; });

TEST(SparseMpc, SolveDoesNotAllocate) {
  if (!testing::AllocationCountingSupported()) GTEST_SKIP() << "allocation counting off (sanitizer)";
  const PlantConfig plant = ReportPlantConfig();
  SparseMpc mpc(plant, ConfigOf({"l1_rate_soft", Motor2Penalty::kL1, 150.0, true}, 200, "sparse"));
  std::vector<double> r(200);
  double v_prev[2] = {0.0, 0.0};
  mpc.Reset(0.0);
  double x = 0.0;
  int solved = 0;
  const testing::AllocationCounter counter;
  for (int k = 0; k < 200; ++k) {
    for (int i = 0; i < 200; ++i) r[static_cast<std::size_t>(i)] = (k + i) % 120 < 60 ? 6.0 : -6.0;
    const MpcStep& s = mpc.Solve(x, 0.1, r, v_prev);
    solved += s.qp.status == QpStatus::kSolved ? 1 : 0;
    x = 0.997 * x + 0.065 * (s.v[0] + 0.1) + 0.057 * s.v[1];
    v_prev[0] = s.v[0];
    v_prev[1] = s.v[1];
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(solved, 200);
  EXPECT_TRUE(mpc.solver(Region::kPositive).allocation_free());
}

TEST(SparseMpc, FactorGrowsLinearlyWithTheHorizon) {
  // The KKT matrix of the sparse form is banded (plus the slack's row): nnz(L) per stage is
  // constant, which is what makes a factorization O(N).
  const PlantConfig plant = ReportPlantConfig();
  const Variant v{"l1_rate_soft", Motor2Penalty::kL1, 150.0, true};
  SparseMpc small(plant, ConfigOf(v, 100, "sparse"));
  SparseMpc large(plant, ConfigOf(v, 1000, "sparse"));
  const double per_stage_small = small.solver(Region::kPositive).factor_nonzeros() / 100.0;
  const double per_stage_large = large.solver(Region::kPositive).factor_nonzeros() / 1000.0;
  EXPECT_LE(per_stage_large, 1.1 * per_stage_small);
  EXPECT_GT(per_stage_small, 0.0);
}

TEST(SparseMpc, CondensedMpcRunsOnTheSparseBackend) {
  // backend: sparse through the factory also solves the condensed QP (dense H) correctly.
  const PlantConfig plant = ReportPlantConfig();
  const Variant v{"rate_soft", Motor2Penalty::kQuadratic, 150.0, true};
  CondensedMpc a(plant, ConfigOf(v, 20, "sparse"));
  CondensedMpc b(plant, ConfigOf(v, 20, "dense"));
  std::vector<double> r(20, 6.0);
  const double v_prev[2] = {0.0, 0.0};
  a.Reset(0.0);
  b.Reset(0.0);
  const MpcStep sa = a.Solve(0.0, 0.2, r, v_prev);
  const MpcStep sb = b.Solve(0.0, 0.2, r, v_prev);
  ASSERT_EQ(sa.qp.status, QpStatus::kSolved);
  EXPECT_NEAR(sa.v[0], sb.v[0], kInputTolerance);
  EXPECT_NEAR(sa.v[1], sb.v[1], kInputTolerance);
  EXPECT_NEAR(sa.qp.objective, sb.qp.objective, kCostTolerance * (1 + std::abs(sb.qp.objective)));
}

}  // namespace
}  // namespace rigmpc
