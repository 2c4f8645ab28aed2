// Every backend on the same QPs (randomized condensed-MPC QPs and degenerate cases), against the
// Ipopt reference: objective to 1e-6, z to 1e-5; KKT to 1e-8 for the active-set backends.
#include <gtest/gtest.h>

#include <string>

#include "qp_test_problems.hpp"
#include "rigmpc/mpc/qp_kkt.hpp"
#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc {
namespace {

using testing::NamedQp;

constexpr double kObjectiveTolerance = 1e-6;
constexpr double kSolutionTolerance = 1e-5;

struct Reference {
  QpResult result;
  Eigen::VectorXd z;
};

Reference SolveWith(const std::string& backend, const QpData& qp) {
  auto solver = MakeQpSolver(backend);
  solver->Setup(qp);
  Reference ref{solver->Solve(), solver->solution()};
  return ref;
}

// KKT tolerance by backend: exact active-set backends 1e-8, the interior point its own.
double KktTolerance(const std::string& backend) { return backend == "ipopt" ? 1e-6 : 1e-8; }

class QpBackendTest : public ::testing::TestWithParam<std::string> {
 protected:
  void ExpectMatchesReference(const NamedQp& p) {
    SCOPED_TRACE(p.name);
    // Accuracy, not the real-time budget: cold solves of the larger random QPs may need more
    // iterations than the default (time-budget) cap allows.
    QpSettings settings;
    settings.max_iterations = 20000;
    auto solver = MakeQpSolver(GetParam(), settings);
    solver->Setup(p.qp);
    const QpResult r = solver->Solve();
    ASSERT_EQ(r.status, QpStatus::kSolved) << ToString(r.status);
    const QpKkt kkt = CheckKkt(p.qp, solver->solution(), solver->multipliers());
    const double tol = KktTolerance(GetParam());
    EXPECT_LE(kkt.stationarity, tol);
    EXPECT_LE(kkt.primal, tol);
    EXPECT_LE(kkt.complementarity, tol);
    EXPECT_LE(kkt.dual_sign, tol);
    EXPECT_NEAR(r.objective, QpObjective(p.qp, solver->solution()),
                1e-9 * (1.0 + std::abs(r.objective)));
    EXPECT_LE(r.max_violation, tol);
    if (GetParam() == "ipopt") return;
    const Reference ref = SolveWith("ipopt", p.qp);
    ASSERT_EQ(ref.result.status, QpStatus::kSolved);
    EXPECT_NEAR(r.objective, ref.result.objective,
                kObjectiveTolerance * (1.0 + std::abs(ref.result.objective)));
    EXPECT_LE((solver->solution() - ref.z).lpNorm<Eigen::Infinity>(), kSolutionTolerance);
  }
};

TEST_P(QpBackendTest, RandomMpcQps) {
  int constrained = 0;
  for (std::uint32_t seed = 1; seed <= 60; ++seed) {
    const NamedQp p = testing::RandomMpcQp(seed);
    ExpectMatchesReference(p);
    auto dense = MakeQpSolver("dense");
    dense->Setup(p.qp);
    constrained += dense->Solve().active_constraints > 0 ? 1 : 0;
  }
  EXPECT_GE(constrained, 30);  // the family binds on most draws
}

TEST_P(QpBackendTest, RandomMpcQpsWithRateRows) {
  for (std::uint32_t seed = 100; seed <= 130; ++seed) {
    ExpectMatchesReference(testing::RandomMpcQp(seed, /*with_rows=*/true));
  }
}

TEST_P(QpBackendTest, DegenerateQps) {
  for (const NamedQp& p : testing::DegenerateQps()) ExpectMatchesReference(p);
}

TEST_P(QpBackendTest, InfeasibleQpsAreReported) {
  for (const NamedQp& p : testing::InfeasibleQps()) {
    SCOPED_TRACE(p.name);
    auto solver = MakeQpSolver(GetParam());
    solver->Setup(p.qp);
    const QpResult r = solver->Solve();
    if (GetParam() == "ipopt") {
      EXPECT_NE(r.status, QpStatus::kSolved);
    } else {
      EXPECT_EQ(r.status, QpStatus::kInfeasible) << ToString(r.status);
    }
    EXPECT_TRUE(solver->solution().allFinite());
  }
}

TEST_P(QpBackendTest, SolveBeforeSetupIsNotSetUp) {
  auto solver = MakeQpSolver(GetParam());
  EXPECT_EQ(solver->Solve().status, QpStatus::kNotSetUp);
}

TEST_P(QpBackendTest, UpdateVectorsChecksSizes) {
  const NamedQp p = testing::RandomMpcQp(7, true);
  auto solver = MakeQpSolver(GetParam());
  solver->Setup(p.qp);
  const Eigen::VectorXd short_g = p.qp.g.head(p.qp.g.size() - 1);
  EXPECT_FALSE(solver->UpdateVectors(short_g, p.qp.lb, p.qp.ub, p.qp.lbA, p.qp.ubA));
  EXPECT_TRUE(solver->UpdateVectors(p.qp.g, p.qp.lb, p.qp.ub, p.qp.lbA, p.qp.ubA));
}

TEST_P(QpBackendTest, UpdateVectorsMatchesFreshSetup) {
  // Set up on one QP's vectors, update to another's: same answer as a fresh Setup.
  NamedQp a = testing::RandomMpcQp(21, true);
  NamedQp b = a;
  b.qp.g = -b.qp.g;
  b.qp.lb *= 0.5;
  b.qp.ub *= 0.5;
  auto solver = MakeQpSolver(GetParam());
  solver->Setup(a.qp);
  solver->Solve();
  ASSERT_TRUE(solver->UpdateVectors(b.qp.g, b.qp.lb, b.qp.ub, b.qp.lbA, b.qp.ubA));
  const QpResult r = solver->Solve();
  ASSERT_EQ(r.status, QpStatus::kSolved);
  const Reference fresh = SolveWith(GetParam(), b.qp);
  EXPECT_LE((solver->solution() - fresh.z).lpNorm<Eigen::Infinity>(), 1e-7);
}

std::vector<std::string> AvailableBackends() {
  std::vector<std::string> names;
  for (const std::string& n : QpBackendNames()) {
    if (QpBackendAvailable(n)) names.push_back(n);
  }
  return names;
}

INSTANTIATE_TEST_SUITE_P(AllBackends, QpBackendTest, ::testing::ValuesIn(AvailableBackends()),
                         [](const ::testing::TestParamInfo<std::string>& param) {
                           return param.param;
                         });

}  // namespace
}  // namespace rigmpc
