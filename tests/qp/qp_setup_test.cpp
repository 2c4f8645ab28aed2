// Setup validation, the backend factory and the status names.
#include <gtest/gtest.h>

#include <limits>

#include "qp_test_problems.hpp"
#include "rigmpc/mpc/qp_kkt.hpp"
#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc {
namespace {

class QpSetupTest : public ::testing::TestWithParam<std::string> {};

void ExpectThrowsMentioning(const std::string& backend, const QpData& qp, const std::string& what) {
  auto solver = MakeQpSolver(backend);
  try {
    solver->Setup(qp);
    ADD_FAILURE() << "expected std::invalid_argument mentioning '" << what << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST_P(QpSetupTest, BadInputsThrowWithClearMessages) {
  const QpData good = testing::RandomMpcQp(1, true).qp;
  const std::string b = GetParam();
  {
    QpData qp = good;
    qp.H.resize(0, 0);
    ExpectThrowsMentioning(b, qp, "H is empty");
  }
  {
    QpData qp = good;
    qp.H.conservativeResize(qp.H.rows(), qp.H.cols() - 1);
    ExpectThrowsMentioning(b, qp, "expected square");
  }
  {
    QpData qp = good;
    qp.H(0, 1) += 1.0;
    ExpectThrowsMentioning(b, qp, "not symmetric");
  }
  {
    QpData qp = good;
    qp.H = -qp.H;
    ExpectThrowsMentioning(b, qp, "not positive definite");
  }
  {
    QpData qp = good;
    qp.H(0, 0) = std::numeric_limits<double>::infinity();
    ExpectThrowsMentioning(b, qp, "H has non-finite");
  }
  {
    QpData qp = good;
    qp.g.conservativeResize(qp.g.size() + 1);
    ExpectThrowsMentioning(b, qp, "QpData.g has size");
  }
  {
    QpData qp = good;
    qp.ub.conservativeResize(qp.ub.size() - 1);
    ExpectThrowsMentioning(b, qp, "QpData.ub has size");
  }
  {
    QpData qp = good;
    qp.lb(2) = std::numeric_limits<double>::quiet_NaN();
    ExpectThrowsMentioning(b, qp, "QpData.lb(2) is NaN");
  }
  {
    QpData qp = good;
    qp.A.conservativeResize(qp.A.rows(), qp.A.cols() + 1);
    ExpectThrowsMentioning(b, qp, "QpData.A is");
  }
  {
    QpData qp = good;
    qp.lbA.conservativeResize(qp.lbA.size() - 1);
    ExpectThrowsMentioning(b, qp, "QpData.lbA has size");
  }
}

TEST_P(QpSetupTest, EmptyRowsAccepted) {
  QpData qp = testing::RandomMpcQp(1).qp;
  qp.A.resize(0, 0);
  qp.lbA.resize(0);
  qp.ubA.resize(0);
  auto solver = MakeQpSolver(GetParam());
  solver->Setup(qp);
  EXPECT_EQ(solver->dims().m_general, 0);
  const QpResult r = solver->Solve();
  EXPECT_EQ(r.status, QpStatus::kSolved);
  EXPECT_EQ(solver->multipliers().size(), qp.g.size());
}

INSTANTIATE_TEST_SUITE_P(AllBackends, QpSetupTest, ::testing::Values("dense", "ipopt"),
                         [](const ::testing::TestParamInfo<std::string>& param) {
                           return param.param;
                         });

TEST(MakeQpSolver, KnownNamesAndUnknownThrows) {
  const std::vector<std::string> names = QpBackendNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "dense"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "ipopt"), names.end());
  EXPECT_TRUE(QpBackendAvailable("dense"));
  EXPECT_FALSE(QpBackendAvailable("nope"));
  EXPECT_EQ(MakeQpSolver("dense")->name(), "dense");
  EXPECT_TRUE(MakeQpSolver("dense")->allocation_free());
  EXPECT_EQ(MakeQpSolver("ipopt")->name(), "ipopt");
  try {
    MakeQpSolver("qpoases");
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown QP backend 'qpoases'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("dense"), std::string::npos);
  }
}

TEST(QpStatus, Names) {
  EXPECT_STREQ(ToString(QpStatus::kSolved), "solved");
  EXPECT_STREQ(ToString(QpStatus::kMaxIterations), "max_iterations");
  EXPECT_STREQ(ToString(QpStatus::kInfeasible), "infeasible");
  EXPECT_STREQ(ToString(QpStatus::kNumericalError), "numerical_error");
  EXPECT_STREQ(ToString(QpStatus::kNotSetUp), "not_set_up");
}

TEST(CheckKkt, DetectsEachResidual) {
  QpData qp;
  qp.H = Eigen::MatrixXd::Identity(2, 2);
  qp.g = Eigen::Vector2d(-2.0, 0.0);
  qp.lb = Eigen::Vector2d(-1.0, -1.0);
  qp.ub = Eigen::Vector2d(1.0, 1.0);
  qp.A.resize(0, 2);
  // Optimum z = (1, 0), y = (1, 0).
  const QpKkt ok = CheckKkt(qp, Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(1.0, 0.0));
  EXPECT_LE(ok.max(), 1e-15);
  const QpKkt bad = CheckKkt(qp, Eigen::Vector2d(1.5, 0.0), Eigen::Vector2d(0.0, -0.5));
  EXPECT_NEAR(bad.primal, 0.5, 1e-15);
  EXPECT_GT(bad.stationarity, 0.4);
  EXPECT_NEAR(bad.complementarity, 0.5, 1e-15);
  EXPECT_THROW(CheckKkt(qp, Eigen::Vector2d(1.0, 0.0), Eigen::Vector3d::Zero()),
               std::invalid_argument);
}

}  // namespace
}  // namespace rigmpc
