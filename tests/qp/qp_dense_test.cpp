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
    // The cold solver is the reference, uncapped: a cold solve of these row QPs takes up to about
    // 300 changes at 2-3 us (about 1 ms, the budget), which the real-time path never does.
    QpSettings uncapped;
    uncapped.max_iterations = 20000;
    DenseQpSolver cold(uncapped), warm;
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
  // Worst case (every change at w = n, two nonzeros per row): about 2.5 us a change at n = 40 with
  // 40 rows (measured 2.7 us on cold solves with rate rows at w ~ 30, qp_bench BM_DenseHardTicks).
  EXPECT_GE(DenseQpSolver::DefaultIterationCap(40, 40), 300);
  EXPECT_GE(DenseQpSolver::DefaultIterationCap(40, 0), 400);
  EXPECT_GE(DenseQpSolver::DefaultIterationCap(600, 800), 8);
  EXPECT_LE(DenseQpSolver::DefaultIterationCap(600, 800), 20);
  // Cold solves of the family: the box QPs (the MPC's default) solve within the budget. A cold
  // solve of the largest QPs with rate and soft rows (n = 120, m = 160) takes longer than the
  // 1 ms budget (measured 0.9-1.1 ms): it may end at the cap, and then only because the charged
  // bound used the budget up.
  int solved = 0;
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const testing::NamedQp p = testing::RandomMpcQp(seed, false);
    DenseQpSolver solver;
    solver.Setup(p.qp);
    const QpResult r = solver.Solve();
    solved += r.status == QpStatus::kSolved;
    if (p.qp.dims().m_general == 0) {
      EXPECT_EQ(r.status, QpStatus::kSolved) << p.name;
      EXPECT_LT(r.iterations, solver.iteration_cap() * 4) << p.name;
    } else if (r.status != QpStatus::kSolved) {
      EXPECT_EQ(r.status, QpStatus::kMaxIterations) << p.name;
      EXPECT_GE(solver.charged_us(), 0.95 * DenseQpSolver::kDefaultBudgetUs) << p.name;
      EXPECT_TRUE(solver.solution().allFinite()) << p.name;
    }
  }
  EXPECT_GE(solved, 18);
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

TEST(DenseQpSolver, TimeBudgetCapReturnsFeasibleFiniteIterate) {
  // The default cap charges each working-set change its worst-case cost against the time budget;
  // a budget that affords only the minimum of changes ends at the cap with a box-feasible,
  // finite iterate.
  const testing::NamedQp p = testing::RandomMpcQp(4, true);
  DenseQpSolver full;
  full.Setup(p.qp);
  const QpResult reference = full.Solve();
  ASSERT_EQ(reference.status, QpStatus::kSolved);
  ASSERT_GT(reference.iterations, 8);
  DenseQpSolver tight;
  tight.Setup(p.qp);
  tight.set_options({.time_budget_us = 1e-3});
  const QpResult r = tight.Solve();
  EXPECT_EQ(r.status, QpStatus::kMaxIterations);
  EXPECT_EQ(r.iterations, 8);  // the floor of changes per solve
  const Eigen::VectorXd& z = tight.solution();
  ASSERT_TRUE(z.allFinite());
  EXPECT_TRUE((z.array() >= p.qp.lb.array()).all());
  EXPECT_TRUE((z.array() <= p.qp.ub.array()).all());
  EXPECT_NEAR(r.objective, QpObjective(p.qp, z), 1e-9 * (1.0 + std::abs(r.objective)));
  EXPECT_NEAR(r.max_violation, MaxViolation(p.qp, z), 1e-12);
  EXPECT_GT(tight.charged_us(), 1e-3);
  EXPECT_LE(full.charged_us(), DenseQpSolver::kDefaultBudgetUs);
}

TEST(DenseQpSolver, BatchAndSeededWorkingSetsGiveTheSameSolution) {
  // Adding every violated bound at once (and seeding with those of z_unc) is another path to the
  // same KKT point as one constraint per iteration (box QPs: where the solver uses it).
  SyntheticMpcOptions o;
  o.horizon = 20;
  const SyntheticQpSequence seq = MakeSyntheticSequence(o, 400, 17);
  ASSERT_EQ(seq.qp.dims().m_general, 0);
  DenseQpSolver single, batch;
  single.set_options({.seed_violated = false, .batch_rounds = 0});
  single.Setup(seq.qp);
  batch.Setup(seq.qp);
  long batch_work = 0, single_iterations = 0, batch_iterations = 0;
  for (int t = 0; t < seq.size(); ++t) {
    single.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
    batch.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
    const QpResult a = single.Solve();
    const QpResult b = batch.Solve();
    batch_work += batch.last_stats().batch_rounds + batch.last_stats().seeded;
    single_iterations += a.iterations;
    batch_iterations += b.iterations;
    single.ShiftWarmStart(seq.stage_vars, seq.stage_rows);
    batch.ShiftWarmStart(seq.stage_vars, seq.stage_rows);
    ASSERT_EQ(a.status, QpStatus::kSolved) << t;
    ASSERT_EQ(b.status, QpStatus::kSolved) << t;
    EXPECT_LE((single.solution() - batch.solution()).lpNorm<Eigen::Infinity>(), 1e-8) << t;
    QpData qp = seq.qp;
    qp.g = seq.g[t];
    qp.lb = seq.lb[t];
    qp.ub = seq.ub[t];
    EXPECT_LE(CheckKkt(qp, batch.solution(), batch.multipliers()).max(), 1e-8) << t;
  }
  EXPECT_GT(batch_work, 0);  // the batch path ran
  std::printf("iterations: one at a time %ld, batches %ld\n", single_iterations, batch_iterations);
}

TEST(DenseQpSolver, DualAndFreeFormsGiveTheSameKktPointTickByTick) {
  // The free-variable form (factor of H_FF) and the Schur form (factor of (H^-1)_WW) are the same
  // iteration on different factors: a warm-started box sequence solved in each (and in kAuto,
  // which switches between them) gives one KKT point per tick. Tight bounds, so that most ticks
  // hold most bounds and kAuto really runs the free form.
  SyntheticMpcOptions o;
  o.horizon = 20;
  o.u_max = 0.4;
  const SyntheticQpSequence seq = MakeSyntheticSequence(o, 400, 29);
  ASSERT_EQ(seq.qp.dims().m_general, 0);
  DenseQpSolver dual, free, automatic;
  dual.set_options({.form = DenseForm::kDual});
  free.set_options({.form = DenseForm::kFree});
  for (DenseQpSolver* s : {&dual, &free, &automatic}) s->Setup(seq.qp);
  int auto_free_ticks = 0, auto_dual_ticks = 0, switches = 0;
  for (int t = 0; t < seq.size(); ++t) {
    QpData qp = seq.qp;
    qp.g = seq.g[t];
    qp.lb = seq.lb[t];
    qp.ub = seq.ub[t];
    for (DenseQpSolver* s : {&dual, &free, &automatic}) {
      s->UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
      ASSERT_EQ(s->Solve().status, QpStatus::kSolved) << t;
      EXPECT_LE(CheckKkt(qp, s->solution(), s->multipliers()).max(), 1e-8) << t;
      s->ShiftWarmStart(seq.stage_vars, seq.stage_rows);
    }
    EXPECT_EQ(dual.last_stats().free_form, 0) << t;
    if (free.last_stats().working_set > 0) {
      EXPECT_EQ(free.last_stats().free_form, 1) << t;
    }
    EXPECT_LE((dual.solution() - free.solution()).lpNorm<Eigen::Infinity>(), 1e-9) << t;
    EXPECT_LE((dual.solution() - automatic.solution()).lpNorm<Eigen::Infinity>(), 1e-9) << t;
    if (automatic.last_stats().working_set > 0) {
      (automatic.last_stats().free_form ? auto_free_ticks : auto_dual_ticks) += 1;
    }
    switches += automatic.last_stats().form_switches;
  }
  std::printf("kAuto: %d ticks in the free form, %d in the dual form, %d switches\n", auto_free_ticks,
              auto_dual_ticks, switches);
  EXPECT_GE(auto_free_ticks, 10);  // both forms ran, and kAuto moved between them
  EXPECT_GE(auto_dual_ticks, 10);
  EXPECT_GT(switches, 0);
}

TEST(DenseQpSolver, FreeFormOnRandomBoxQpsMatchesTheDualForm) {
  for (std::uint32_t seed = 1; seed <= 60; ++seed) {
    const testing::NamedQp p = testing::RandomMpcQp(seed);
    SCOPED_TRACE(p.name);
    QpSettings uncapped;
    uncapped.max_iterations = 20000;
    DenseQpSolver dual(uncapped), free(uncapped);
    dual.set_options({.form = DenseForm::kDual});
    free.set_options({.form = DenseForm::kFree});
    dual.Setup(p.qp);
    free.Setup(p.qp);
    const QpResult a = dual.Solve();
    const QpResult b = free.Solve();
    ASSERT_EQ(a.status, QpStatus::kSolved);
    ASSERT_EQ(b.status, QpStatus::kSolved);
    EXPECT_LE(CheckKkt(p.qp, free.solution(), free.multipliers()).max(), 1e-8);
    EXPECT_LE((dual.solution() - free.solution()).lpNorm<Eigen::Infinity>(), 1e-8);
    EXPECT_NEAR(a.objective, b.objective, 1e-10 * (1.0 + std::abs(a.objective)));
  }
}

// One cold QP of the synthetic family: from x0 toward the preview r, with the stage layout hint.
QpData ColdMpcQp(const SyntheticMpcOptions& o, double x0, const Eigen::VectorXd& r) {
  const SyntheticMpc mpc(o);
  QpData qp = mpc.Fixed();
  mpc.Update(x0, Eigen::Vector2d::Zero(), r, &qp);
  qp.stage_vars = mpc.stage_vars();
  return qp;
}

// The same QP solved with the layout hint and without it (stage_vars = 0: no saturation test).
void ExpectSameAsWithoutTheHint(const QpData& qp, const DenseQpSolver& hinted, const QpResult& r) {
  QpData plain = qp;
  plain.stage_vars = 0;
  DenseQpSolver reference;
  reference.Setup(plain);
  const QpResult expected = reference.Solve();
  ASSERT_EQ(expected.status, QpStatus::kSolved);
  ASSERT_EQ(r.status, QpStatus::kSolved);
  EXPECT_EQ(reference.last_stats().saturated, 0);
  EXPECT_LE(CheckKkt(qp, hinted.solution(), hinted.multipliers()).max(), 1e-8);
  EXPECT_LE((hinted.solution() - reference.solution()).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LE((hinted.multipliers() - reference.multipliers()).lpNorm<Eigen::Infinity>(), 1e-7);
  EXPECT_NEAR(r.objective, expected.objective, 1e-10 * (1.0 + std::abs(expected.objective)));
}

TEST(DenseQpSolver, SaturationTestSolvesAColdStepIntoEveryLimit) {
  // From rest toward a reference far beyond what the limits reach: every move of the horizon at
  // its upper limit is the solution, found by the one product of the test (no iterations), and
  // the next, warm-started tick goes on from that working set.
  SyntheticMpcOptions o;
  o.horizon = 20;
  o.u_max = 0.4;
  const QpData qp = ColdMpcQp(o, 0.0, Eigen::VectorXd::Constant(o.horizon, 6.0));
  DenseQpSolver s;
  s.Setup(qp);
  testing::AllocationCounter counter;
  const QpResult r = s.Solve();
  if (testing::AllocationCountingSupported()) {
    EXPECT_EQ(counter.count(), 0u);  // the test's path is the real-time path too
  }
  EXPECT_EQ(s.last_stats().saturated, 1);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.active_constraints, qp.dims().n);
  EXPECT_EQ(r.max_violation, 0.0);
  EXPECT_TRUE((s.solution().array() == o.u_max).all());
  ExpectSameAsWithoutTheHint(qp, s, r);

  // The next tick (a little closer, hot-started from every bound): the same answer as a cold solve.
  const QpData next = ColdMpcQp(o, 0.05, Eigen::VectorXd::Constant(o.horizon, 6.0));
  s.ShiftWarmStart(qp.stage_vars, 0);
  s.UpdateVectors(next.g, next.lb, next.ub, next.lbA, next.ubA);
  const QpResult r2 = s.Solve();
  EXPECT_EQ(s.last_stats().saturated, 0);  // warm: the test is for cold starts only
  ExpectSameAsWithoutTheHint(next, s, r2);
}

TEST(DenseQpSolver, SaturationTestFailsOverToTheIterationWhenALimitIsNotOptimal) {
  // A short pulse in the preview: both inputs leave the box at stage 0 (the test runs), but the
  // later moves come back inside (the test's multipliers have the wrong sign somewhere), so the
  // usual iteration gives the answer, the same as without the layout hint.
  SyntheticMpcOptions o;
  o.horizon = 20;
  o.u_max = 0.4;
  Eigen::VectorXd r = Eigen::VectorXd::Zero(o.horizon);
  r.head(2).setConstant(3.0);
  const QpData qp = ColdMpcQp(o, 0.0, r);
  DenseQpSolver s;
  s.Setup(qp);
  const QpResult result = s.Solve();
  EXPECT_EQ(s.last_stats().saturated, 0);
  EXPECT_GT(result.active_constraints, 0);
  EXPECT_LT(result.active_constraints, qp.dims().n);
  Eigen::VectorXd z_unc(qp.dims().n);
  s.SolveUnconstrained(z_unc);
  EXPECT_GT(z_unc(0), o.u_max);  // the test really ran: both channels beyond the limit at stage 0
  EXPECT_GT(z_unc(1), o.u_max);
  ExpectSameAsWithoutTheHint(qp, s, result);
}

TEST(DenseQpSolver, SaturationTestNeverChangesTheAnswerOnRandomQps) {
  // The random family (plants, weights, limits, states), box QPs and QPs with rows (where the hint
  // is ignored): with the hint, the same solution as without it.
  int saturated = 0;
  for (std::uint32_t seed = 1; seed <= 80; ++seed) {
    for (bool rows : {false, true}) {
      testing::NamedQp p = testing::RandomMpcQp(seed, rows);
      SCOPED_TRACE(p.name);
      p.qp.stage_vars = p.stage_vars;
      QpSettings uncapped;
      uncapped.max_iterations = 20000;
      DenseQpSolver s(uncapped);
      s.Setup(p.qp);
      const QpResult r = s.Solve();
      saturated += s.last_stats().saturated;
      if (rows) {
        EXPECT_EQ(s.last_stats().saturated, 0);
      }
      QpData plain = p.qp;
      plain.stage_vars = 0;
      DenseQpSolver reference(uncapped);
      reference.Setup(plain);
      const QpResult expected = reference.Solve();
      ASSERT_EQ(r.status, expected.status);
      EXPECT_LE((s.solution() - reference.solution()).lpNorm<Eigen::Infinity>(), 1e-9);
    }
  }
  std::printf("saturation test answered %d of 160 random QPs\n", saturated);
}

TEST(UpdatableCholesky, BlockAppendMatchesSingleAppendsAndKeepsU) {
  std::mt19937 rng(7);
  std::normal_distribution<double> nd;
  const int n = 14;
  Eigen::MatrixXd B(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) B(i, j) = nd(rng);
  }
  const Eigen::MatrixXd M = B * B.transpose() + Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd r = Eigen::VectorXd::NullaryExpr(n, [&] { return nd(rng); });
  UpdatableCholesky chol;
  chol.Reserve(n);
  Eigen::VectorXd col(n), l(n), u(n + 1);
  for (int k = 0; k < 4; ++k) {  // 4 single appends, u = L^-1 r kept
    col.head(k) = M.col(k).head(k);
    const double d = chol.ComputeNewRow(col, M(k, k), l);
    chol.Append(l, d);
    u(k) = (r(k) - l.head(k).dot(u.head(k))) / chol.Diagonal(k);
  }
  const int b = 7;  // rows 4..10 in one block
  std::vector<double> C(4 * b), S(b * b);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < b; ++j) C[i * b + j] = M(i, 4 + j);
  for (int j = 0; j < b; ++j)
    for (int q = 0; q < b; ++q) S[j * b + q] = M(4 + j, 4 + q);
  ASSERT_EQ(chol.AppendBlock(C.data(), S.data(), b, 1e-11, u.data(), r.data() + 4), b);
  ASSERT_EQ(chol.size(), 11);
  const Eigen::MatrixXd Mw = M.topLeftCorner(11, 11);
  Eigen::VectorXd x = r.head(11);
  chol.Solve(x);
  EXPECT_LE((Mw * x - r.head(11)).norm(), 1e-10 * r.head(11).norm());
  Eigen::VectorXd y = u.head(11);  // L^-T u = M^-1 r
  chol.SolveTransposed(y);
  EXPECT_LE((y - x).norm(), 1e-10 * (1.0 + x.norm()));
  chol.Remove(2, u.data());  // a removal keeps u = L^-1 r consistent
  std::vector<int> keep;
  for (int i = 0; i < 11; ++i)
    if (i != 2) keep.push_back(i);
  Eigen::MatrixXd M2(10, 10);
  Eigen::VectorXd r2(10);
  for (int i = 0; i < 10; ++i) {
    r2(i) = r(keep[i]);
    for (int j = 0; j < 10; ++j) M2(i, j) = M(keep[i], keep[j]);
  }
  Eigen::VectorXd y2 = u.head(10);
  chol.SolveTransposed(y2);
  EXPECT_LE((M2 * y2 - r2).norm(), 1e-10 * r2.norm());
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
