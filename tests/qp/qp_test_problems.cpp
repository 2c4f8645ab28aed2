#include "qp_test_problems.hpp"

#include <cmath>
#include <limits>
#include <random>

namespace rigmpc::testing {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double LogUniform(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(std::log(lo), std::log(hi));
  return std::exp(u(rng));
}

Eigen::MatrixXd RandomSpd(std::mt19937& rng, int n) {
  std::normal_distribution<double> nd;
  Eigen::MatrixXd B(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) B(i, j) = nd(rng);
  }
  return B * B.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
}

QpData SmallQp(std::uint32_t seed, int n, int m) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd;
  QpData qp;
  qp.H = RandomSpd(rng, n);
  qp.g = Eigen::VectorXd::NullaryExpr(n, [&] { return 3.0 * nd(rng); });
  qp.lb = Eigen::VectorXd::Constant(n, -1.0);
  qp.ub = Eigen::VectorXd::Constant(n, 1.0);
  qp.A.setZero(m, n);
  qp.lbA = Eigen::VectorXd::Constant(m, -kInf);
  qp.ubA = Eigen::VectorXd::Constant(m, kInf);
  return qp;
}

}  // namespace

NamedQp RandomMpcQp(std::uint32_t seed, bool with_rows) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  const int horizons[] = {5, 10, 20, 40};
  SyntheticMpcOptions o;
  o.horizon = horizons[rng() % 4];
  o.a = uniform(0.9, 0.999);
  o.b1 = uniform(0.02, 0.2);
  o.b2 = uniform(0.02, 0.2);
  o.w = uniform(-0.01, 0.01);
  o.q = uniform(0.5, 2.0);
  o.r1 = LogUniform(rng, 1e-4, 1e-1);
  o.r2 = o.r1 * uniform(1.0, 50.0);
  o.s1 = LogUniform(rng, 1e-4, 1e-1);
  o.s2 = LogUniform(rng, 1e-4, 1e-1);
  o.u_max = uniform(0.5, 2.5);
  o.du_max = (with_rows || u01(rng) < 0.5) ? uniform(0.05, 0.5) : 0.0;
  o.soft_speed_limit = u01(rng) < 0.3;
  o.y_max = uniform(2.0, 6.0);
  o.slack_quadratic = LogUniform(rng, 1e-3, 1.0);
  o.slack_linear = uniform(1.0, 100.0);
  const SyntheticMpc mpc(o);
  NamedQp out;
  out.name = "mpc_seed" + std::to_string(seed);
  out.qp = mpc.Fixed();
  out.stage_vars = mpc.stage_vars();
  out.stage_rows = mpc.stage_rows();
  Eigen::VectorXd r(o.horizon);
  double level = uniform(-8.0, 8.0);
  for (int k = 0; k < o.horizon; ++k) {
    if (u01(rng) < 0.1) level = uniform(-8.0, 8.0);
    r(k) = level;
  }
  const Eigen::Vector2d u_prev(uniform(-o.u_max, o.u_max), uniform(-o.u_max, o.u_max));
  mpc.Update(uniform(-6.0, 6.0), u_prev, r, &out.qp);
  return out;
}

std::vector<NamedQp> DegenerateQps() {
  std::vector<NamedQp> qps;
  {  // Unconstrained minimizer far outside the box in every coordinate.
    QpData qp = SmallQp(1, 6, 0);
    qp.A.resize(0, 0);
    qp.g = -100.0 * qp.H * Eigen::VectorXd::Ones(6);
    qps.push_back({"all_bounds_active", qp});
  }
  {  // Some variables fixed (lb == ub), one at a value the cost pulls away from.
    QpData qp = SmallQp(2, 6, 2);
    qp.lb(1) = qp.ub(1) = 0.5;
    qp.lb(4) = qp.ub(4) = -0.25;
    qp.A.row(0) << 1, 1, 1, 0, 0, 0;
    qp.ubA(0) = 0.3;
    qps.push_back({"fixed_variables", qp});
  }
  {  // A row parallel to a bound, both binding: 2 z0 <= 2 ub0 and z0 <= ub0.
    QpData qp = SmallQp(3, 5, 2);
    qp.g = -50.0 * qp.H * Eigen::VectorXd::Ones(5);
    qp.A(0, 0) = 2.0;
    qp.ubA(0) = 2.0;
    qp.A(1, 0) = 1.0;
    qp.A(1, 1) = 1.0;
    qp.ubA(1) = 1.5;
    qps.push_back({"row_parallel_to_bound", qp});
  }
  {  // A row parallel to a bound and tighter: the row binds, the bound does not.
    QpData qp = SmallQp(4, 5, 1);
    qp.g = -50.0 * qp.H * Eigen::VectorXd::Ones(5);
    qp.A(0, 2) = -3.0;
    qp.lbA(0) = -1.5;  // z2 <= 0.5
    qps.push_back({"row_tighter_than_bound", qp});
  }
  {  // Equality rows and a coupled inequality.
    QpData qp = SmallQp(5, 6, 3);
    qp.A.row(0) << 1, -1, 0, 0, 0, 0;
    qp.lbA(0) = qp.ubA(0) = 0.2;
    qp.A.row(1) << 0, 0, 1, 1, 1, 1;
    qp.lbA(1) = qp.ubA(1) = -0.5;
    qp.A.row(2) << 1, 1, 1, 1, 1, 1;
    qp.ubA(2) = 0.0;
    qps.push_back({"equality_rows", qp});
  }
  {  // More binding constraints than variables: rate-limit rows with every bound active.
    QpData qp = SmallQp(6, 4, 3);
    qp.g = 40.0 * qp.H * Eigen::VectorXd::Ones(4);  // pulls every z to its lower bound
    qp.A.row(0) << 1, -1, 0, 0;
    qp.A.row(1) << 0, 1, -1, 0;
    qp.A.row(2) << 0, 0, 1, -1;
    qp.lbA.setConstant(-0.0);
    qp.ubA.setConstant(0.0);  // z0 = z1 = z2 = z3 forced by equalities
    qp.lbA(2) = -0.5;
    qps.push_back({"more_active_than_variables", qp});
  }
  {  // The unconstrained optimum is feasible.
    QpData qp = SmallQp(7, 5, 1);
    qp.g = -0.01 * qp.H * Eigen::VectorXd::Ones(5);
    qp.A.row(0).setOnes();
    qp.ubA(0) = 1.0;
    qps.push_back({"unconstrained_feasible", qp});
  }
  {  // Infinite bounds on some variables, one-sided rows.
    QpData qp = SmallQp(8, 6, 2);
    qp.lb(0) = -kInf;
    qp.ub(3) = kInf;
    qp.lb(5) = -kInf;
    qp.ub(5) = kInf;
    qp.A.row(0) << 1, 0, 0, 0, 0, 1;
    qp.lbA(0) = 2.0;
    qp.A.row(1) << 0, 0, 0, 1, 0, -1;
    qp.ubA(1) = -0.5;
    qps.push_back({"infinite_bounds", qp});
  }
  return qps;
}

std::vector<NamedQp> InfeasibleQps() {
  std::vector<NamedQp> qps;
  {
    QpData qp = SmallQp(11, 4, 1);
    qp.A.row(0) << 1, 1, 0, 0;
    qp.lbA(0) = 1.0;
    qp.ubA(0) = 0.5;
    qps.push_back({"lbA_above_ubA", qp});
  }
  {
    QpData qp = SmallQp(12, 4, 0);
    qp.lb(2) = 1.0;
    qp.ub(2) = 0.0;
    qps.push_back({"lb_above_ub", qp});
  }
  {
    QpData qp = SmallQp(13, 4, 1);
    qp.A.row(0) << 1, 0, 0, 0;
    qp.lbA(0) = 2.0;  // z0 >= 2 but z0 <= 1
    qps.push_back({"row_contradicts_box", qp});
  }
  {
    QpData qp = SmallQp(14, 4, 2);
    qp.A.row(0) << 1, 1, 1, 1;
    qp.lbA(0) = 1.0;
    qp.A.row(1) << 1, 1, 1, 1;
    qp.ubA(1) = 0.0;  // sum >= 1 and sum <= 0
    qps.push_back({"rows_contradict", qp});
  }
  return qps;
}

}  // namespace rigmpc::testing
