// The dense real-time solver: warm start, the iteration cap, no allocation, the Cholesky updates.
#include <gtest/gtest.h>

#include <random>

#include "alloc_counter.hpp"
#include "qp_test_problems.hpp"
#include "rigmpc/mpc/qp_cholesky.hpp"
#include "rigmpc/mpc/qp_dense.hpp"
#include "rigmpc/mpc/qp_kkt.hpp"
#include "rigmpc/mpc/qp_synthetic.hpp"

namespace rigmpc {
namespace {

SyntheticMpcOptions SequenceOptions(int horizon, bool soft) {
  SyntheticMpcOptions o;
  o.horizon = horizon;
  o.du_max = 0.3;
  o.soft_speed_limit = soft;
  o.y_max = 5.0;
  return o;
}

TEST(DenseQpSolver, WarmStartFromShiftedSolutionSameAnswerFewerIterations) {
  for (bool soft : {false, true}) {
    SCOPED_TRACE(soft ? "soft limits" : "box and rate rows");
    const SyntheticQpSequence seq = MakeSyntheticSequence(SequenceOptions(20, soft), 400, 5);
    DenseQpSolver cold, warm;
    cold.Setup(seq.qp);
    warm.Setup(seq.qp);
    long cold_iterations = 0, warm_iterations = 0;
    int constrained_ticks = 0;
    for (int t = 0; t < seq.size(); ++t) {
      cold.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
      warm.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
      const QpResult rc = cold.Solve();
      const QpResult rw = warm.Solve();
      warm.ShiftWarmStart(seq.stage_vars, seq.stage_rows);
      ASSERT_EQ(rc.status, QpStatus::kSolved) << t;
      ASSERT_EQ(rw.status, QpStatus::kSolved) << t;
      EXPECT_LE((cold.solution() - warm.solution()).lpNorm<Eigen::Infinity>(), 1e-8) << t;
      EXPECT_NEAR(rc.objective, rw.objective, 1e-8 * (1.0 + std::abs(rc.objective))) << t;
      cold_iterations += rc.iterations;
      warm_iterations += rw.iterations;
      constrained_ticks += rc.active_constraints > 0 ? 1 : 0;
    }
    EXPECT_GE(constrained_ticks, seq.size() / 5);
    EXPECT_LT(warm_iterations, cold_iterations / 2)
        << "cold " << cold_iterations << " warm " << warm_iterations;
  }
}

TEST(DenseQpSolver, ExplicitWarmStartWithTheOptimalSetTakesNoWorkingSetChanges) {
  const testing::NamedQp p = testing::RandomMpcQp(3, true);
  DenseQpSolver solver;
  solver.Setup(p.qp);
  const QpResult first = solver.Solve();
  ASSERT_EQ(first.status, QpStatus::kSolved);
  ASSERT_GT(first.iterations, 0);
  const std::vector<ActiveSide> set(solver.active_set().begin(), solver.active_set().end());
  const Eigen::VectorXd z = solver.solution();
  solver.SetWarmStart(set);
  const QpResult again = solver.Solve();
  ASSERT_EQ(again.status, QpStatus::kSolved);
  EXPECT_EQ(again.iterations, 0);
  EXPECT_LE((solver.solution() - z).lpNorm<Eigen::Infinity>(), 1e-10);
}

TEST(DenseQpSolver, BadWarmStartStillConverges) {
  const testing::NamedQp p = testing::RandomMpcQp(9, true);
  DenseQpSolver reference, solver;
  reference.Setup(p.qp);
  ASSERT_EQ(reference.Solve().status, QpStatus::kSolved);
  solver.Setup(p.qp);
  std::vector<ActiveSide> wrong(static_cast<std::size_t>(p.qp.dims().constraints()));
  for (std::size_t k = 0; k < wrong.size(); ++k) {
    wrong[k] = k % 3 == 0 ? ActiveSide::kUpper : (k % 3 == 1 ? ActiveSide::kLower
                                                             : ActiveSide::kInactive);
  }
  solver.SetWarmStart(wrong);
  ASSERT_EQ(solver.Solve().status, QpStatus::kSolved);
  EXPECT_LE((solver.solution() - reference.solution()).lpNorm<Eigen::Infinity>(), 1e-8);
  const QpKkt kkt = CheckKkt(p.qp, solver.solution(), solver.multipliers());
  EXPECT_LE(kkt.max(), 1e-8);
}

TEST(DenseQpSolver, IterationCapReturnsFeasibleFiniteIterate) {
  const testing::NamedQp p = testing::RandomMpcQp(4, true);
  DenseQpSolver uncapped;
  uncapped.Setup(p.qp);
  const QpResult full = uncapped.Solve();
  ASSERT_EQ(full.status, QpStatus::kSolved);
  ASSERT_GE(full.iterations, 3);
  QpSettings settings;
  settings.max_iterations = 2;
  DenseQpSolver capped(settings);
  capped.Setup(p.qp);
  EXPECT_EQ(capped.iteration_cap(), 2);
  const QpResult r = capped.Solve();
  EXPECT_EQ(r.status, QpStatus::kMaxIterations);
  EXPECT_EQ(r.iterations, 2);
  const Eigen::VectorXd& z = capped.solution();
  ASSERT_TRUE(z.allFinite());
  EXPECT_TRUE((z.array() >= p.qp.lb.array()).all());
  EXPECT_TRUE((z.array() <= p.qp.ub.array()).all());
  EXPECT_NEAR(r.objective, QpObjective(p.qp, z), 1e-9 * (1.0 + std::abs(r.objective)));
  EXPECT_NEAR(r.max_violation, MaxViolation(p.qp, z), 1e-12);
  // The clipped iterate may violate the rows (and then beat the optimum): the caller checks it.
  if (r.max_violation <= 1e-9) {
    EXPECT_GE(r.objective, full.objective - 1e-9);
  }
}

TEST(DenseQpSolver, DefaultCapCoversTheFamily) {
  EXPECT_GE(DenseQpSolver::DefaultIterationCap(40, 40), 500);
  EXPECT_GE(DenseQpSolver::DefaultIterationCap(600, 800), 8);
  EXPECT_LE(DenseQpSolver::DefaultIterationCap(600, 800), 20);
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const testing::NamedQp p = testing::RandomMpcQp(seed, false);
    DenseQpSolver solver;
    solver.Setup(p.qp);
    const QpResult r = solver.Solve();
    EXPECT_EQ(r.status, QpStatus::kSolved) << p.name;
    EXPECT_LT(r.iterations, solver.iteration_cap()) << p.name;
  }
}

TEST(DenseQpSolver, UnconstrainedFeasibleTakesZeroIterations) {
  for (const testing::NamedQp& p : testing::DegenerateQps()) {
    if (p.name != "unconstrained_feasible") continue;
    DenseQpSolver solver;
    solver.Setup(p.qp);
    const QpResult r = solver.Solve();
    EXPECT_EQ(r.status, QpStatus::kSolved);
    EXPECT_EQ(r.iterations, 0);
    EXPECT_EQ(r.active_constraints, 0);
    Eigen::VectorXd z(p.qp.g.size());
    solver.SolveUnconstrained(z);
    EXPECT_LE((z - solver.solution()).norm(), 1e-14);
  }
}

TEST(DenseQpSolver, NonFiniteGradientIsNumericalErrorWithFiniteSolution) {
  testing::NamedQp p = testing::RandomMpcQp(2);
  DenseQpSolver solver;
  solver.Setup(p.qp);
  p.qp.g(0) = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(solver.UpdateVectors(p.qp.g, p.qp.lb, p.qp.ub, p.qp.lbA, p.qp.ubA));
  EXPECT_EQ(solver.Solve().status, QpStatus::kNumericalError);
  EXPECT_TRUE(solver.solution().allFinite());
}

TEST(DenseQpSolver, UpdateSolveAndShiftDoNotAllocate) {
  if (!testing::AllocationCountingSupported()) GTEST_SKIP() << "allocation counting unsupported";
  for (bool soft : {false, true}) {
    const SyntheticQpSequence seq = MakeSyntheticSequence(SequenceOptions(30, soft), 300, 11);
    DenseQpSolver solver;
    solver.Setup(seq.qp);
    long iterations = 0;
    std::size_t allocations = 0;
    for (int t = 0; t < seq.size(); ++t) {
      testing::AllocationCounter counter;
      solver.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
      const QpResult r = solver.Solve();
      solver.ShiftWarmStart(seq.stage_vars, seq.stage_rows);
      allocations += counter.count();
      iterations += r.iterations;
    }
    EXPECT_EQ(allocations, 0u);
    EXPECT_GT(iterations, 0);  // the active-set path ran
  }
}

TEST(DenseQpSolver, AllocationCounterSeesAllocations) {
  if (!testing::AllocationCountingSupported()) GTEST_SKIP() << "allocation counting unsupported";
  testing::AllocationCounter counter;
  Eigen::VectorXd v(100);
  auto p = std::make_unique<int>(3);
  EXPECT_GE(counter.count(), 2u);
  EXPECT_EQ(*p + static_cast<int>(v.size()), 103);
}

TEST(UpdatableCholesky, AppendRemoveMatchesRefactorization) {
  std::mt19937 rng(42);
  std::normal_distribution<double> nd;
  const int n = 12;
  Eigen::MatrixXd B(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) B(i, j) = nd(rng);
  }
  const Eigen::MatrixXd M = B * B.transpose() + Eigen::MatrixXd::Identity(n, n);
  UpdatableCholesky chol;
  chol.Reserve(n);
  std::vector<int> idx;
  Eigen::VectorXd col(n), l(n);
  auto append = [&](int k) {
    for (std::size_t p = 0; p < idx.size(); ++p) col(static_cast<Eigen::Index>(p)) = M(idx[p], k);
    const double d = chol.ComputeNewRow(col, M(k, k), l);
    ASSERT_GT(d, 0.0);
    chol.Append(l, d);
    idx.push_back(k);
  };
  for (int k : {3, 7, 1, 9, 0, 5, 11}) append(k);
  chol.Remove(2);
  idx.erase(idx.begin() + 2);
  chol.Remove(0);
  idx.erase(idx.begin());
  append(4);
  chol.Remove(static_cast<int>(idx.size()) - 1);
  idx.pop_back();
  append(2);
  const int w = static_cast<int>(idx.size());
  ASSERT_EQ(chol.size(), w);
  Eigen::MatrixXd Mw(w, w);
  for (int i = 0; i < w; ++i) {
    for (int j = 0; j < w; ++j) Mw(i, j) = M(idx[i], idx[j]);
  }
  Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(n, [&] { return nd(rng); });
  Eigen::VectorXd x = b;
  chol.Solve(x);
  EXPECT_LE((Mw * x.head(w) - b.head(w)).norm(), 1e-10 * b.head(w).norm());
}

}  // namespace
}  // namespace rigmpc
