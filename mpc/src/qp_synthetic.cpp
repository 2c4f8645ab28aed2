#include "rigmpc/mpc/qp_synthetic.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "rigmpc/mpc/qp_dense.hpp"

namespace rigmpc {

SyntheticMpc::SyntheticMpc(const SyntheticMpcOptions& options)
    : options_(options),
      stage_vars_(options.soft_speed_limit ? 3 : 2),
      stage_rows_((options.du_max > 0.0 ? 2 : 0) + (options.soft_speed_limit ? 2 : 0)) {
  const SyntheticMpcOptions& o = options_;
  const int N = o.horizon;
  const int nv = n();
  gamma_.setZero(N, nv);
  for (int k = 0; k < N; ++k) {
    for (int j = 0; j <= k; ++j) {
      const double p = std::pow(o.a, k - j);
      gamma_(k, stage_vars_ * j) = p * o.b1;
      gamma_(k, stage_vars_ * j + 1) = p * o.b2;
    }
  }
  H_ = 2.0 * o.q * gamma_.transpose() * gamma_;
  for (int k = 0; k < N; ++k) {
    for (int i = 0; i < 2; ++i) {
      const int v = stage_vars_ * k + i;
      const double s = i == 0 ? o.s1 : o.s2;
      H_(v, v) += 2.0 * ((i == 0 ? o.r1 : o.r2) + s);
      if (k + 1 < N) {  // (u_k+1 - u_k)^2 couples v and v + stage
        H_(v, v) += 2.0 * s;
        H_(v, v + stage_vars_) -= 2.0 * s;
        H_(v + stage_vars_, v) -= 2.0 * s;
      }
    }
    if (o.soft_speed_limit) H_(stage_vars_ * k + 2, stage_vars_ * k + 2) += 2.0 * o.slack_quadratic;
  }
  A_.setZero(m(), nv);
  for (int k = 0; k < N; ++k) {
    int row = stage_rows_ * k;
    if (o.du_max > 0.0) {
      for (int i = 0; i < 2; ++i, ++row) {
        A_(row, stage_vars_ * k + i) = 1.0;
        if (k > 0) A_(row, stage_vars_ * (k - 1) + i) = -1.0;
      }
    }
    if (o.soft_speed_limit) {
      A_.row(row) = gamma_.row(k);
      A_(row, stage_vars_ * k + 2) = -1.0;  // x - s <= y_max
      A_.row(row + 1) = gamma_.row(k);
      A_(row + 1, stage_vars_ * k + 2) = 1.0;  // x + s >= -y_max
    }
  }
}

QpData SyntheticMpc::Fixed() const {
  QpData qp;
  qp.H = H_;
  qp.A = A_;
  Update(0.0, Eigen::Vector2d::Zero(), Eigen::VectorXd::Zero(options_.horizon), &qp);
  return qp;
}

void SyntheticMpc::Update(double x0, const Eigen::Vector2d& u_prev,
                          const Eigen::Ref<const Eigen::VectorXd>& r, QpData* qp) const {
  const SyntheticMpcOptions& o = options_;
  const int N = o.horizon;
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::VectorXd free(N);
  double x = x0;
  for (int k = 0; k < N; ++k) {
    x = o.a * x + o.w;
    free(k) = x;
  }
  qp->g = 2.0 * o.q * gamma_.transpose() * (free - r);
  qp->g(0) -= 2.0 * o.s1 * u_prev(0);
  qp->g(1) -= 2.0 * o.s2 * u_prev(1);
  qp->lb.resize(n());
  qp->ub.resize(n());
  qp->lbA.resize(m());
  qp->ubA.resize(m());
  for (int k = 0; k < N; ++k) {
    for (int i = 0; i < 2; ++i) {
      qp->lb(stage_vars_ * k + i) = -o.u_max;
      qp->ub(stage_vars_ * k + i) = o.u_max;
    }
    int row = stage_rows_ * k;
    if (o.du_max > 0.0) {
      for (int i = 0; i < 2; ++i, ++row) {
        const double base = k == 0 ? u_prev(i) : 0.0;
        qp->lbA(row) = base - o.du_max;
        qp->ubA(row) = base + o.du_max;
      }
    }
    if (o.soft_speed_limit) {
      const int s = stage_vars_ * k + 2;
      qp->g(s) += o.slack_linear;
      qp->lb(s) = 0.0;
      qp->ub(s) = inf;
      qp->lbA(row) = -inf;
      qp->ubA(row) = o.y_max - free(k);
      qp->lbA(row + 1) = -o.y_max - free(k);
      qp->ubA(row + 1) = inf;
    }
  }
}

double SyntheticMpc::Plant(double x, const Eigen::Vector2d& u) const {
  return options_.a * x + options_.b1 * u(0) + options_.b2 * u(1) + options_.w;
}

void SyntheticQpSequence::Load(int t, QpData* out) const {
  out->g = g[t];
  out->lb = lb[t];
  out->ub = ub[t];
  out->lbA = lbA[t];
  out->ubA = ubA[t];
}

SyntheticQpSequence MakeSyntheticSequence(const SyntheticMpcOptions& options, int ticks,
                                  std::uint32_t seed) {
  const SyntheticMpc mpc(options);
  const int N = options.horizon;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> level(-6.0, 6.0);
  std::uniform_int_distribution<int> hold(60, 200);
  // Reference over ticks + N: random steps, one 4 Hz sine segment (Ts = 5 ms).
  const int total = ticks + N + 1;
  Eigen::VectorXd ref(total);
  int t = 0;
  bool sine = false;
  while (t < total) {
    const int len = hold(rng);
    const double c = level(rng);
    for (int i = 0; i < len && t < total; ++i, ++t) {
      ref(t) = sine ? 3.0 + std::sin(2.0 * std::numbers::pi * 4.0 * 0.005 * i) : c;
    }
    sine = !sine && (rng() % 4 == 0);
  }
  SyntheticQpSequence seq;
  seq.qp = mpc.Fixed();
  seq.stage_vars = mpc.stage_vars();
  seq.stage_rows = mpc.stage_rows();
  DenseQpSolver solver;
  solver.Setup(seq.qp);
  double x = 0.0;
  Eigen::Vector2d u = Eigen::Vector2d::Zero();
  QpData& qp = seq.qp;
  for (int k = 0; k < ticks; ++k) {
    mpc.Update(x, u, ref.segment(k + 1, N), &qp);
    seq.g.push_back(qp.g);
    seq.lb.push_back(qp.lb);
    seq.ub.push_back(qp.ub);
    seq.lbA.push_back(qp.lbA);
    seq.ubA.push_back(qp.ubA);
    solver.UpdateVectors(qp.g, qp.lb, qp.ub, qp.lbA, qp.ubA);
    solver.Solve();
    solver.ShiftWarmStart(seq.stage_vars, seq.stage_rows);
    u = solver.solution().head(2);
    x = mpc.Plant(x, u);
  }
  seq.Load(0, &qp);
  return seq;
}

}  // namespace rigmpc
