#include "rigmpc/mpc/sparse_mpc.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/SparseCore>

namespace rigmpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

SparseMpc::SparseMpc(const PlantConfig& plant, const MpcConfig& config)
    : cfg_(config), landing_(config.landing_time_constant, plant.ts, config.horizon) {
  if (cfg_.horizon < 1) throw std::invalid_argument("mpc.horizon must be >= 1");
  N_ = cfg_.horizon;
  stage_vars_ = cfg_.motor2_penalty == Motor2Penalty::kL1 ? 4 : 3;
  has_rate_ = cfg_.rate_limit > 0;
  has_slack_ = cfg_.soft_speed_limit;
  stage_rows_ = 1 + (has_rate_ ? 2 : 0) + (has_slack_ ? 2 : 0);
  n_ = N_ * stage_vars_ + (has_slack_ ? 1 : 0);
  m_ = N_ * stage_rows_;
  ts_ = plant.ts;
  speed_limit_ = plant.speed_limit;
  box_ = EffectiveInputBox(plant, cfg_);
  QpSettings settings;
  settings.max_iterations = cfg_.max_iterations;
  for (Region r : {Region::kPositive, Region::kNegative}) {
    RegionQp& reg = regions_[Index(r)];
    reg.solver.set_settings(settings);
    BuildRegion(plant, r, reg);
  }
  lbA_ = regions_[0].qp.lbA;
  ubA_ = regions_[0].qp.ubA;
  targets_.setZero(2 * N_);
  plan_v_.setZero(2 * N_);
}

void SparseMpc::BuildRegion(const PlantConfig& plant, Region r, RegionQp& out) {
  out.model = Discretize(CombinedModel(plant, r), plant.ts);
  const double A = out.model.Ad;
  const double b[2] = {out.model.Bd(0), out.model.Bd(1)};
  const double q = cfg_.tracking_weight;
  const double R[2] = {cfg_.input_weights[0], cfg_.input_weights[1]};
  const double S[2] = {cfg_.move_weights[0], cfg_.move_weights[1]};
  out.terminal = TerminalWeight(out.model, cfg_);
  const int N = N_;
  auto qx = [&](int j) { return j == N - 1 ? out.terminal : q; };

  // The largest diagonal entry of the condensed Hessian Hv (for the split curvature):
  // Hv(2j+m, 2j+m) = 2 b_m^2 sum_{i>=j} q_i A^{2(i-j)} + 2 R_m + 2 S_m (2 or 1).
  double scale = 0.0, c = 0.0;
  for (int j = N - 1; j >= 0; --j) {
    c = qx(j) + A * A * c;
    for (int m = 0; m < 2; ++m)
      scale = std::max(scale, 2.0 * b[m] * b[m] * c + 2.0 * R[m] + 2.0 * S[m] * (j + 1 < N ? 2.0 : 1.0));
  }
  const double curvature = kSplitCurvature * scale;

  // v-space coefficient of each decision variable of motor m at stage j (v2 = p - n with L1).
  struct Term {
    int var;
    double coef;
  };
  auto motor = [&](int j, int m, Term out_terms[2]) {
    if (m == 0 || stage_vars_ == 3) {
      out_terms[0] = {V1(j) + m, 1.0};
      return 1;
    }
    out_terms[0] = {V1(j) + 1, 1.0};
    out_terms[1] = {V1(j) + 2, -1.0};
    return 2;
  };

  std::vector<Eigen::Triplet<double>> h;
  auto add_outer = [&](int j1, int m1, int j2, int m2, double value) {  // value * v_{j1,m1} v_{j2,m2}
    Term t1[2], t2[2];
    const int k1 = motor(j1, m1, t1), k2 = motor(j2, m2, t2);
    for (int a = 0; a < k1; ++a)
      for (int bb = 0; bb < k2; ++bb) h.emplace_back(t1[a].var, t2[bb].var, value * t1[a].coef * t2[bb].coef);
  };
  for (int j = 0; j < N; ++j) {
    for (int m = 0; m < 2; ++m) {
      add_outer(j, m, j, m, 2.0 * R[m] + 2.0 * S[m] * (j + 1 < N ? 2.0 : 1.0));
      if (j + 1 < N) {
        add_outer(j, m, j + 1, m, -2.0 * S[m]);
        add_outer(j + 1, m, j, m, -2.0 * S[m]);
      }
    }
    if (stage_vars_ == 4) {
      h.emplace_back(V1(j) + 1, V1(j) + 1, curvature);
      h.emplace_back(V1(j) + 2, V1(j) + 2, curvature);
    }
    h.emplace_back(X(j), X(j), 2.0 * qx(j));
  }
  if (has_slack_) h.emplace_back(n_ - 1, n_ - 1, curvature);
  SparseQpData& qp = out.qp;
  qp.H.resize(n_, n_);
  qp.H.setFromTriplets(h.begin(), h.end());
  qp.g.setZero(n_);

  qp.lb = Eigen::VectorXd::Constant(n_, -kInf);
  qp.ub = Eigen::VectorXd::Constant(n_, kInf);
  WriteInputBounds(qp.lb, qp.ub);
  if (has_slack_) {
    qp.lb(n_ - 1) = 0.0;
    qp.ub(n_ - 1) = kInf;
  }

  std::vector<Eigen::Triplet<double>> a;
  qp.lbA = Eigen::VectorXd::Constant(m_, -kInf);
  qp.ubA = Eigen::VectorXd::Constant(m_, kInf);
  for (int j = 0; j < N; ++j) {
    int row = j * stage_rows_;
    // Dynamics: x_{j+1} - A x_j - b1 v1_j - b2 v2_j = b1 d (+ A x0 at j = 0).
    a.emplace_back(row, X(j), 1.0);
    if (j > 0) a.emplace_back(row, X(j - 1), -A);
    for (int m = 0; m < 2; ++m) {
      Term t[2];
      const int k = motor(j, m, t);
      for (int i = 0; i < k; ++i) a.emplace_back(row, t[i].var, -b[m] * t[i].coef);
    }
    qp.lbA(row) = qp.ubA(row) = 0.0;
    ++row;
    if (has_rate_) {
      for (int m = 0; m < 2; ++m, ++row) {
        Term t[2];
        int k = motor(j, m, t);
        for (int i = 0; i < k; ++i) a.emplace_back(row, t[i].var, t[i].coef);
        if (j > 0) {
          k = motor(j - 1, m, t);
          for (int i = 0; i < k; ++i) a.emplace_back(row, t[i].var, -t[i].coef);
        }
      }
    }
    if (has_slack_) {
      a.emplace_back(row, X(j), 1.0);
      a.emplace_back(row, n_ - 1, -1.0);
      qp.ubA(row) = speed_limit_;
      a.emplace_back(row + 1, X(j), 1.0);
      a.emplace_back(row + 1, n_ - 1, 1.0);
      qp.lbA(row + 1) = -speed_limit_;
    }
  }
  qp.A.resize(m_, n_);
  qp.A.setFromTriplets(a.begin(), a.end());
  out.solver.Setup(qp);
}

void SparseMpc::Reset(double x0) noexcept {
  region_ = RegionOf(x0);
  have_plan_ = false;
  landing_.Reset(x0);
  plan_v_.setZero();
}

void SparseMpc::WriteInputBounds(Eigen::VectorXd& lb, Eigen::VectorXd& ub) const noexcept {
  for (int j = 0; j < N_; ++j) WriteStageInputBounds(lb, ub, V1(j), stage_vars_ == 4, box_);
}

void SparseMpc::set_input_range(int i, double lo, double hi) noexcept {
  box_.lo[static_cast<std::size_t>(i)] = lo;
  box_.hi[static_cast<std::size_t>(i)] = hi;
  for (auto& r : regions_) WriteInputBounds(r.qp.lb, r.qp.ub);
}

void SparseMpc::SteadyStateTarget(Region reg, double r, double d, double out[2]) const noexcept {
  rigmpc::SteadyStateTarget(regions_[Index(reg)].model, box_, r, d, out);
}

void SparseMpc::DecisionToCommands(const Eigen::VectorXd& w, Eigen::VectorXd& v) const noexcept {
  for (int j = 0; j < N_; ++j) {
    const int k = V1(j);
    v(2 * j) = w(k);
    v(2 * j + 1) = stage_vars_ == 4 ? w(k + 1) - w(k + 2) : w(k + 1);
  }
}

void SparseMpc::UseFallback(MpcStep& step) noexcept {
  FallbackPlan(have_plan_, plan_v_, targets_, box_, step.v);
  step.fallback = true;
}

const MpcStep& SparseMpc::Solve(double x0, double d, std::span<const double> r,
                                const double v_prev[2]) noexcept {
  region_ = ScheduleRegion(region_, x0, cfg_.region_hysteresis);
  RegionQp& reg = regions_[Index(region_)];
  const double A = reg.model.Ad;
  const double b[2] = {reg.model.Bd(0), reg.model.Bd(1)};
  const double R[2] = {cfg_.input_weights[0], cfg_.input_weights[1]};
  const double S[2] = {cfg_.move_weights[0], cfg_.move_weights[1]};
  const int N = N_;
  const std::span<const double> tracked = landing_.Shape(r);
  auto ref = [&](int i) { return PreviewAt(tracked, i, x0); };

  Eigen::VectorXd& g = reg.qp.g;
  double constant = 0.0;
  for (int j = 0; j < N; ++j) {
    double t[2];
    SteadyStateTarget(region_, ref(j), d, t);
    targets_(2 * j) = t[0];
    targets_(2 * j + 1) = t[1];
    double gv[2];
    for (int m = 0; m < 2; ++m) {
      gv[m] = -2.0 * R[m] * t[m];
      constant += R[m] * t[m] * t[m];
      if (j == 0) {
        gv[m] -= 2.0 * S[m] * v_prev[m];
        constant += S[m] * v_prev[m] * v_prev[m];
      }
    }
    const int k = V1(j);
    g(k) = gv[0];
    if (stage_vars_ == 4) {
      g(k + 1) = gv[1] + cfg_.l1_weight;
      g(k + 2) = -gv[1] + cfg_.l1_weight;
    } else {
      g(k + 1) = gv[1];
    }
    const double q = j == N - 1 ? reg.terminal : cfg_.tracking_weight;
    const double rj = ref(j);
    g(X(j)) = -2.0 * q * rj;
    constant += q * rj * rj;
  }
  if (has_slack_) g(n_ - 1) = cfg_.soft_limit_penalty;

  const double delta = cfg_.rate_limit * ts_;
  for (int j = 0; j < N; ++j) {
    int row = j * stage_rows_;
    lbA_(row) = ubA_(row) = b[0] * d + (j == 0 ? A * x0 : 0.0);
    ++row;
    if (has_rate_) {
      for (int m = 0; m < 2; ++m, ++row) {
        lbA_(row) = (j == 0 ? v_prev[m] : 0.0) - delta;
        ubA_(row) = (j == 0 ? v_prev[m] : 0.0) + delta;
      }
    }
  }
  reg.qp.lbA = lbA_;
  reg.qp.ubA = ubA_;
  reg.solver.UpdateVectors(g, reg.qp.lb, reg.qp.ub, lbA_, ubA_);
  x0_ = x0;
  d_ = d;
  constant_ = constant;
  data_region_ = region_;

  MpcStep& step = step_;
  step.fallback = false;
  step.region = region_;
  // Warm start: the previous tick's iterate shifted by one stage, when it was solved in this region.
  if (have_plan_ && plan_region_ == region_) reg.solver.ShiftWarmStart(stage_vars_, stage_rows_);
  else reg.solver.ClearWarmStart();
  step.qp = reg.solver.Solve();
  const bool usable = (step.qp.status == QpStatus::kSolved || step.qp.status == QpStatus::kMaxIterations) &&
                      reg.solver.solution().allFinite();
  if (usable) {
    DecisionToCommands(reg.solver.solution(), plan_v_);
    if (stage_vars_ == 4) {
      const std::span<const ActiveSide> active = reg.solver.active_set();
      for (int j = 0; j < N; ++j) {
        const auto k = static_cast<std::size_t>(V1(j));
        if (active[k + 1] == ActiveSide::kLower && active[k + 2] == ActiveSide::kLower) plan_v_(2 * j + 1) = 0.0;
      }
    }
    step.v[0] = plan_v_(0);
    step.v[1] = plan_v_(1);
    have_plan_ = true;
    plan_region_ = region_;
  } else {
    UseFallback(step);
  }
  cost_ = step.qp.objective + constant_;
  step.target[0] = targets_(0);
  step.target[1] = targets_(1);
  step.predicted_next = A * x0 + b[0] * (step.v[0] + d) + b[1] * step.v[1];
  return step;
}

double SparseMpc::Cost(const Eigen::VectorXd& w) const {
  const RegionQp& reg = regions_[Index(data_region_)];
  return SparseQpObjective(reg.qp, w) + constant_;
}

void SparseMpc::LiftCommands(const Eigen::VectorXd& v, Eigen::VectorXd& w) const {
  const DiscreteScalarModel& m = regions_[Index(data_region_)].model;
  w.setZero(n_);
  double x = x0_, slack = 0.0;
  for (int j = 0; j < N_; ++j) {
    const int k = V1(j);
    w(k) = v(2 * j);
    if (stage_vars_ == 4) {
      w(k + 1) = std::max(v(2 * j + 1), 0.0);
      w(k + 2) = std::max(-v(2 * j + 1), 0.0);
    } else {
      w(k + 1) = v(2 * j + 1);
    }
    x = m.Ad * x + m.Bd(0) * (v(2 * j) + d_) + m.Bd(1) * v(2 * j + 1);
    w(X(j)) = x;
    slack = std::max(slack, std::abs(x) - speed_limit_);
  }
  if (has_slack_) w(n_ - 1) = slack;
}

}  // namespace rigmpc
