#include "rigmpc/mpc/condensed_mpc.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rigmpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

CondensedMpc::CondensedMpc(const PlantConfig& plant, const MpcConfig& config)
    : cfg_(config), landing_(config.landing_time_constant, plant.ts, config.horizon) {
  if (cfg_.horizon < 1) throw std::invalid_argument("mpc.horizon must be >= 1");
  N_ = cfg_.horizon;
  stage_vars_ = cfg_.motor2_penalty == Motor2Penalty::kL1 ? 3 : 2;
  const bool rate = cfg_.rate_limit > 0;
  has_slack_ = cfg_.soft_speed_limit;
  stage_rows_ = (rate ? 2 : 0) + (has_slack_ ? 2 : 0);
  n_ = N_ * stage_vars_ + (has_slack_ ? 1 : 0);
  m_ = N_ * stage_rows_;
  ts_ = plant.ts;
  speed_limit_ = plant.speed_limit;
  box_ = EffectiveInputBox(plant, cfg_);
  hedge_ = cfg_.delay_hedge_margin > 0 && N_ >= 2;
  for (Region r : {Region::kPositive, Region::kNegative}) BuildRegion(plant, r, regions_[Index(r)]);

  g_v_.setZero(2 * N_);
  g_.setZero(n_);
  lb_ = regions_[0].qp.lb;
  ub_ = regions_[0].qp.ub;
  lbA_ = regions_[0].qp.lbA;
  ubA_ = regions_[0].qp.ubA;
  rho_.setZero(N_);
  targets_.setZero(2 * N_);
  plan_v_.setZero(2 * N_);
  v_work_.setZero(2 * N_);
  warm_.assign(static_cast<std::size_t>(n_ + m_), ActiveSide::kInactive);
  if (hedge_) hedge_warm_.assign(static_cast<std::size_t>(n_ + 1 + m_ + 2 * (N_ - 1)), ActiveSide::kInactive);
}

void CondensedMpc::BuildRegion(const PlantConfig& plant, Region r, RegionQp& out) {
  out.model = Discretize(CombinedModel(plant, r), plant.ts);
  const double A = out.model.Ad;
  const double b[2] = {out.model.Bd(0), out.model.Bd(1)};
  const double q = cfg_.tracking_weight;
  const double R[2] = {cfg_.input_weights[0], cfg_.input_weights[1]};
  const double S[2] = {cfg_.move_weights[0], cfg_.move_weights[1]};

  out.terminal = TerminalWeight(out.model, cfg_);
  const int N = N_;
  out.qx = Eigen::VectorXd::Constant(N, q);
  out.qx(N - 1) = out.terminal;
  out.phi.resize(N);
  out.cd.resize(N);
  double a_pow = 1.0, sum = 0.0;
  for (int i = 0; i < N; ++i) {
    sum += a_pow;      // sum_{k<=i} A^k
    a_pow *= A;        // A^{i+1}
    out.phi(i) = a_pow;
    out.cd(i) = b[0] * sum;
  }
  // Gamma(i, 2j+m) = A^{i-j} b_m for j <= i: x_{i+1} depends on v_0 .. v_i.
  Eigen::MatrixXd gamma = Eigen::MatrixXd::Zero(N, 2 * N);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j <= i; ++j)
      for (int m = 0; m < 2; ++m) gamma(i, 2 * j + m) = std::pow(A, i - j) * b[m];

  Eigen::MatrixXd Hv = 2.0 * gamma.transpose() * out.qx.asDiagonal() * gamma;
  for (int j = 0; j < N; ++j)
    for (int m = 0; m < 2; ++m) {
      const int k = 2 * j + m;
      Hv(k, k) += 2.0 * R[m];
      // Move suppression: (v_j - v_{j-1})' S (v_j - v_{j-1}); v_{-1} is data, v_N does not exist.
      Hv(k, k) += 2.0 * S[m] * (j + 1 < N ? 2.0 : 1.0);
      if (j + 1 < N) {
        Hv(k, k + 2) -= 2.0 * S[m];
        Hv(k + 2, k) -= 2.0 * S[m];
      }
    }
  out.g_x0 = 2.0 * gamma.transpose() * out.qx.cwiseProduct(out.phi);
  out.g_d = 2.0 * gamma.transpose() * out.qx.cwiseProduct(out.cd);

  // T maps the decision vector to the effective commands: v1 = w0, v2 = w1 (- w2 with L1).
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(2 * N, n_);
  for (int j = 0; j < N; ++j) {
    T(2 * j, j * stage_vars_) = 1.0;
    T(2 * j + 1, j * stage_vars_ + 1) = 1.0;
    if (stage_vars_ == 3) T(2 * j + 1, j * stage_vars_ + 2) = -1.0;
  }
  QpData& qp = out.qp;
  qp.H = T.transpose() * Hv * T;
  const double scale = Hv.diagonal().maxCoeff();
  if (stage_vars_ == 3)
    for (int j = 0; j < N; ++j) {
      qp.H(j * 3 + 1, j * 3 + 1) += kSplitCurvature * scale;
      qp.H(j * 3 + 2, j * 3 + 2) += kSplitCurvature * scale;
    }
  if (has_slack_) qp.H(n_ - 1, n_ - 1) += kSplitCurvature * scale;
  qp.H = 0.5 * (qp.H + qp.H.transpose());
  qp.g.setZero(n_);

  qp.lb.resize(n_);
  qp.ub.resize(n_);
  WriteInputBounds(qp.lb, qp.ub);
  if (has_slack_) {
    qp.lb(n_ - 1) = 0.0;
    qp.ub(n_ - 1) = kInf;
  }

  // General rows, stage-major: [rate v1, rate v2][soft upper, soft lower] per stage.
  qp.A = Eigen::MatrixXd::Zero(m_, n_);
  qp.lbA = Eigen::VectorXd::Constant(m_, -kInf);
  qp.ubA = Eigen::VectorXd::Constant(m_, kInf);
  const Eigen::MatrixXd gammaT = gamma * T;
  for (int j = 0; j < N; ++j) {
    int row = j * stage_rows_;
    if (cfg_.rate_limit > 0) {
      for (int m = 0; m < 2; ++m, ++row) {
        Eigen::RowVectorXd dv = Eigen::RowVectorXd::Zero(2 * N);
        dv(2 * j + m) = 1.0;
        if (j > 0) dv(2 * (j - 1) + m) = -1.0;
        qp.A.row(row) = dv * T;
      }
    }
    if (has_slack_) {
      qp.A.row(row) = gammaT.row(j);
      qp.A(row, n_ - 1) = -1.0;  // x_{j+1} - s <= ymax
      qp.A.row(row + 1) = gammaT.row(j);
      qp.A(row + 1, n_ - 1) = 1.0;  // x_{j+1} + s >= -ymax
    }
  }

  qp.stage_vars = stage_vars_;
  QpSettings settings;
  settings.max_iterations = cfg_.max_iterations;
  out.solver = MakeQpSolver(cfg_.backend, settings);
  out.solver->Setup(qp);
  if (hedge_) BuildHedge(gammaT, kSplitCurvature * scale, out);
}

void CondensedMpc::BuildHedge(const Eigen::MatrixXd& gammaT, double slack_curvature, RegionQp& out) {
  // The plain QP with one more variable (the hedge's slack, last) and two rows per stage 1 .. N-1
  // after its own: x'_{j+1} - s <= r_j + margin and x'_{j+1} + s >= r_j - margin, where x'_{j+1}
  // takes v[0 .. j-1] as x_j does (gammaT's row j - 1) plus data.
  const QpData& qp = out.qp;
  const int n = n_ + 1, m = m_ + 2 * (N_ - 1);
  QpData& h = out.hedge_qp;
  h.H = Eigen::MatrixXd::Zero(n, n);
  h.H.topLeftCorner(n_, n_) = qp.H;
  h.H(n_, n_) = slack_curvature;
  h.g.setZero(n);
  h.lb.resize(n);
  h.ub.resize(n);
  h.lb.head(n_) = qp.lb;
  h.ub.head(n_) = qp.ub;
  h.lb(n_) = 0.0;
  h.ub(n_) = kInf;
  h.A = Eigen::MatrixXd::Zero(m, n);
  h.A.topLeftCorner(m_, n_) = qp.A;
  h.lbA = Eigen::VectorXd::Constant(m, -kInf);
  h.ubA = Eigen::VectorXd::Constant(m, kInf);
  h.lbA.head(m_) = qp.lbA;
  h.ubA.head(m_) = qp.ubA;
  for (int j = 1; j < N_; ++j) {
    const int row = m_ + 2 * (j - 1);
    h.A.row(row).head(n_) = gammaT.row(j - 1);
    h.A(row, n_) = -1.0;
    h.A.row(row + 1).head(n_) = gammaT.row(j - 1);
    h.A(row + 1, n_) = 1.0;
  }
  h.stage_vars = stage_vars_;
  QpSettings settings;
  settings.max_iterations = cfg_.max_iterations;
  out.hedge_solver = MakeQpSolver(cfg_.backend, settings);
  out.hedge_solver->Setup(h);
}

const QpData& CondensedMpc::hedged_qp(Region r) const noexcept {
  const RegionQp& reg = regions_[Index(r)];
  return hedge_ ? reg.hedge_qp : reg.qp;
}

void CondensedMpc::Reset(double x0) noexcept {
  region_ = RegionOf(x0);
  have_plan_ = false;
  plan_hedged_ = hedged_ = false;
  x_late_ = std::numeric_limits<double>::quiet_NaN();
  landing_.Reset(x0);
  plan_v_.setZero();
  for (auto& r : regions_) r.solver->ClearWarmStart();
}

void CondensedMpc::WriteInputBounds(Eigen::VectorXd& lb, Eigen::VectorXd& ub) const noexcept {
  for (int j = 0; j < N_; ++j) WriteStageInputBounds(lb, ub, j * stage_vars_, stage_vars_ == 3, box_);
}

void CondensedMpc::set_input_range(int i, double lo, double hi) noexcept {
  box_.lo[static_cast<std::size_t>(i)] = lo;
  box_.hi[static_cast<std::size_t>(i)] = hi;
  for (auto& r : regions_) WriteInputBounds(r.qp.lb, r.qp.ub);
}

bool CondensedMpc::WriteHedgeRows(RegionQp& reg, double x0, double d, std::span<const double> r) noexcept {
  const double margin = cfg_.delay_hedge_margin;
  auto ref = [&](int i) { return PreviewAt(r, i, x0); };
  // The landing: the stages from which the preview holds its last value to the horizon's end.
  const double target = ref(N_ - 1);
  if (ref(N_ - 2) != target) return false;  // no landing in view (a sine)
  int held = N_ - 2;
  while (held > 1 && ref(held - 1) == target) --held;
  const bool from_below = target >= x0;
  // A late plant already past the margin is held where it is: no push takes it further.
  const double bound = from_below ? std::max(target + margin, x_late_) : std::min(target - margin, x_late_);
  QpData& h = reg.hedge_qp;
  for (int j = 1; j < N_; ++j) {
    const int row = m_ + 2 * (j - 1);
    // x'_{j+1} less its decision part: x'_1 and d through j ticks (phi(j - 1) = Ad^j).
    const double c = reg.phi(j - 1) * x_late_ + reg.cd(j - 1) * d;
    const bool landing = j >= held;
    h.ubA(row) = landing && from_below ? bound - c : kInf;
    h.lbA(row + 1) = landing && !from_below ? bound - c : -kInf;
  }
  return true;
}

void CondensedMpc::SteadyStateTarget(Region reg, double r, double d, double out[2]) const noexcept {
  rigmpc::SteadyStateTarget(regions_[Index(reg)].model, box_, r, d, out);
}

void CondensedMpc::DecisionToCommands(const Eigen::VectorXd& z, Eigen::VectorXd& v) const noexcept {
  for (int j = 0; j < N_; ++j) {
    const int k = j * stage_vars_;
    v(2 * j) = z(k);
    v(2 * j + 1) = stage_vars_ == 3 ? z(k + 1) - z(k + 2) : z(k + 1);
  }
}

// The hedged QP's layout: the plain QP's variables (the stages, then a soft-limit slack), the
// hedge's slack, the plain QP's rows, then two rows per stage 1 .. N-1. Each part shifts by its own
// stage; slacks keep their side; a part the other QP does not have starts inactive.
void CondensedMpc::BuildWarmStart(const RegionQp& from, bool from_hedged, Region to) noexcept {
  const std::span<const ActiveSide> old = from_hedged ? from.hedge_solver->active_set() : from.solver->active_set();
  if (old.size() != (from_hedged ? hedge_warm_.size() : warm_.size())) return;
  const auto at = [](int k) { return static_cast<std::size_t>(k); };
  const int staged = N_ * stage_vars_, extra = n_ - staged;  // extra: the soft-limit slack, if any
  const int old_rows = from_hedged ? n_ + 1 : n_;            // where the old plain rows start
  ShiftActiveSet(old.first(at(staged)), staged, stage_vars_, 0, std::span<ActiveSide>(warm_).first(at(staged)));
  std::copy_n(old.begin() + staged, extra, warm_.begin() + staged);
  ShiftActiveSet(old.subspan(at(old_rows), at(m_)), 0, 0, stage_rows_, std::span<ActiveSide>(warm_).subspan(at(n_), at(m_)));
  if (!hedged_) {
    regions_[Index(to)].solver->SetWarmStart(warm_);
    return;
  }
  const std::span<ActiveSide> out(hedge_warm_);
  const int rows = 2 * (N_ - 1);
  std::copy_n(warm_.begin(), n_, out.begin());
  out[at(n_)] = from_hedged ? old[at(n_)] : ActiveSide::kInactive;
  std::copy_n(warm_.begin() + n_, m_, out.begin() + n_ + 1);
  if (from_hedged) ShiftActiveSet(old.last(at(rows)), 0, 0, 2, out.last(at(rows)));
  else std::fill(out.end() - rows, out.end(), ActiveSide::kInactive);
  regions_[Index(to)].hedge_solver->SetWarmStart(out);
}

void CondensedMpc::UseFallback(MpcStep& step) noexcept {
  FallbackPlan(have_plan_, plan_v_, targets_, box_, step.v);
  step.fallback = true;
}

const MpcStep& CondensedMpc::Solve(double x0, double d, std::span<const double> r,
                                   const double v_prev[2]) noexcept {
  // Gain schedule with hysteresis around zero speed; the estimate carries over unchanged and the
  // move suppression on v_prev keeps the command from jumping at the switch.
  region_ = ScheduleRegion(region_, x0, cfg_.region_hysteresis);
  RegionQp& reg = regions_[Index(region_)];
  const double A = reg.model.Ad;
  const double b[2] = {reg.model.Bd(0), reg.model.Bd(1)};
  const double R[2] = {cfg_.input_weights[0], cfg_.input_weights[1]};
  const double S[2] = {cfg_.move_weights[0], cfg_.move_weights[1]};
  const int N = N_;
  const std::span<const double> tracked = landing_.Shape(r);
  auto ref = [&](int i) { return PreviewAt(tracked, i, x0); };

  for (int j = 0; j < N; ++j) {
    double t[2];
    SteadyStateTarget(region_, ref(j), d, t);
    targets_(2 * j) = t[0];
    targets_(2 * j + 1) = t[1];
  }
  rho_(N - 1) = reg.qx(N - 1) * ref(N - 1);
  for (int j = N - 2; j >= 0; --j) rho_(j) = reg.qx(j) * ref(j) + A * rho_(j + 1);
  for (int j = 0; j < N; ++j)
    for (int m = 0; m < 2; ++m) {
      const int k = 2 * j + m;
      g_v_(k) = reg.g_x0(k) * x0 + reg.g_d(k) * d - 2.0 * b[m] * rho_(j) - 2.0 * R[m] * targets_(k);
      if (j == 0) g_v_(k) -= 2.0 * S[m] * v_prev[m];
    }
  for (int j = 0; j < N; ++j) {
    const int k = j * stage_vars_;
    g_(k) = g_v_(2 * j);
    g_(k + 1) = g_v_(2 * j + 1);
    if (stage_vars_ == 3) {
      g_(k + 1) += cfg_.l1_weight;
      g_(k + 2) = -g_v_(2 * j + 1) + cfg_.l1_weight;
    }
  }
  if (has_slack_) g_(n_ - 1) = cfg_.soft_limit_penalty;

  if (m_ > 0) {
    const double delta = cfg_.rate_limit * ts_;
    for (int j = 0; j < N; ++j) {
      int row = j * stage_rows_;
      if (cfg_.rate_limit > 0) {
        for (int m = 0; m < 2; ++m, ++row) {
          lbA_(row) = (j == 0 ? v_prev[m] : 0.0) - delta;
          ubA_(row) = (j == 0 ? v_prev[m] : 0.0) + delta;
        }
      }
      if (has_slack_) {
        const double c = reg.phi(j) * x0 + reg.cd(j) * d;
        ubA_(row) = speed_limit_ - c;
        lbA_(row + 1) = -speed_limit_ - c;
      }
    }
  }

  reg.qp.g = g_;
  if (m_ > 0) {
    reg.qp.lbA = lbA_;
    reg.qp.ubA = ubA_;
  }
  hedged_ = hedge_ && std::isfinite(x_late_) && WriteHedgeRows(reg, x0, d, r);
  x_late_ = std::numeric_limits<double>::quiet_NaN();
  QpSolver& solver = hedged_ ? *reg.hedge_solver : *reg.solver;
  if (hedged_) {
    // The plain QP's vectors, then the slack's (its bounds are the setup's) and the rows'.
    QpData& h = reg.hedge_qp;
    h.g.head(n_) = g_;
    h.g(n_) = cfg_.soft_limit_penalty;
    h.lb.head(n_) = reg.qp.lb;
    h.ub.head(n_) = reg.qp.ub;
    if (m_ > 0) {
      h.lbA.head(m_) = lbA_;
      h.ubA.head(m_) = ubA_;
    }
    solver.UpdateVectors(h.g, h.lb, h.ub, h.lbA, h.ubA);
  } else {
    solver.UpdateVectors(g_, reg.qp.lb, reg.qp.ub, lbA_, ubA_);
  }
  if (have_plan_) BuildWarmStart(regions_[Index(plan_region_)], plan_hedged_, region_);

  MpcStep& step = step_;
  step.fallback = false;
  step.region = region_;
  step.qp = solver.Solve();
  const bool usable = (step.qp.status == QpStatus::kSolved || step.qp.status == QpStatus::kMaxIterations) &&
                      solver.solution().allFinite();
  if (usable) {
    DecisionToCommands(solver.solution(), plan_v_);
    if (stage_vars_ == 3) {
      // With L1, u2 is exactly zero where both halves of the split sit on their zero bound; the
      // solver's z holds them there only to rounding.
      const std::span<const ActiveSide> active = solver.active_set();
      for (int j = 0; j < N; ++j) {
        const auto k = static_cast<std::size_t>(j * 3);
        if (active[k + 1] == ActiveSide::kLower && active[k + 2] == ActiveSide::kLower) plan_v_(2 * j + 1) = 0.0;
      }
    }
    step.v[0] = plan_v_(0);
    step.v[1] = plan_v_(1);
    have_plan_ = true;
    plan_region_ = region_;
    plan_hedged_ = hedged_;
  } else {
    UseFallback(step);
  }
  step.target[0] = targets_(0);
  step.target[1] = targets_(1);
  step.predicted_next = reg.phi(0) * x0 + reg.cd(0) * d + b[0] * step.v[0] + b[1] * step.v[1];
  return step;
}

}  // namespace rigmpc
