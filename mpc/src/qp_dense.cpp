#include "rigmpc/mpc/qp_dense.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rigmpc {

namespace {

// A new row whose Schur pivot is below this fraction of its diagonal depends on the working set.
constexpr double kDependentTolerance = 1e-11;
// Time budget of one solve and the measured cost of one iteration (qp_dense.hpp):
// t(n, w) = 0.5 us + 0.011 us * n + 0.0008 us * w^2, evaluated at w = n / 2.
constexpr double kBudgetUs = 1000.0;
constexpr double kIterationUs0 = 0.5, kIterationUsPerVar = 0.011, kIterationUsPerW2 = 0.0008;
constexpr int kMinCap = 8;
constexpr int kMaxCap = 20000;
// WarmSign() of a constraint the warm set does not hold.
constexpr std::int8_t kNotWanted = 2;

}  // namespace

int DenseQpSolver::DefaultIterationCap(int n, int m) noexcept {
  (void)m;  // the rows enter through the working-set size, bounded by n
  const double w = 0.5 * std::max(n, 1);
  const double t = kIterationUs0 + kIterationUsPerVar * n + kIterationUsPerW2 * w * w;
  return std::clamp(static_cast<int>(kBudgetUs / t), kMinCap, kMaxCap);
}

void DenseQpSolver::Setup(const QpData& qp) {
  set_up_ = false;
  ValidateQpData(qp);
  const QpDims d = qp.dims();
  n_ = d.n;
  m_ = d.m_general;
  ResizeOutputs(d);
  H_ = 0.5 * (qp.H + qp.H.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(H_);
  Eigen::MatrixXd Hinv = llt.solve(Eigen::MatrixXd::Identity(n_, n_));
  Hinv = (0.5 * (Hinv + Hinv.transpose())).eval();
  G_.resize(n_, n_ + m_);
  G_.leftCols(n_) = Hinv;
  if (m_ > 0) G_.rightCols(m_) = Hinv * qp.A.transpose();

  row_start_.assign(static_cast<std::size_t>(m_ + 1), 0);
  col_.clear();
  val_.clear();
  for (int j = 0; j < m_; ++j) {
    for (int i = 0; i < n_; ++i) {
      if (qp.A(j, i) != 0.0) {
        col_.push_back(i);
        val_.push_back(qp.A(j, i));
      }
    }
    row_start_[j + 1] = static_cast<int>(col_.size());
  }

  g_ = qp.g;
  lo_.resize(n_ + m_);
  hi_.resize(n_ + m_);
  lo_.head(n_) = qp.lb;
  hi_.head(n_) = qp.ub;
  if (m_ > 0) {
    lo_.tail(m_) = qp.lbA;
    hi_.tail(m_) = qp.ubA;
  }
  z_unc_.setZero(n_);
  z_.setZero(n_);
  az_.setZero(m_);
  tmp_.setZero(n_);
  chol_.Reserve(n_);
  w_index_.assign(static_cast<std::size_t>(n_), -1);
  w_sign_.assign(static_cast<std::size_t>(n_), 0);
  position_.assign(static_cast<std::size_t>(n_ + m_), -1);
  w_size_ = 0;
  y_.setZero(n_);
  y_star_.setZero(n_);
  column_.setZero(n_);
  row_.setZero(n_);
  warm_.assign(static_cast<std::size_t>(n_ + m_), ActiveSide::kInactive);
  warm_requested_ = false;
  out_index_.assign(static_cast<std::size_t>(n_), -1);
  out_count_ = 0;
  cap_ = settings_.max_iterations > 0 ? settings_.max_iterations : DefaultIterationCap(n_, m_);
  set_up_ = true;
}

bool DenseQpSolver::UpdateVectors(const Eigen::Ref<const Eigen::VectorXd>& g,
                                  const Eigen::Ref<const Eigen::VectorXd>& lb,
                                  const Eigen::Ref<const Eigen::VectorXd>& ub,
                                  const Eigen::Ref<const Eigen::VectorXd>& lbA,
                                  const Eigen::Ref<const Eigen::VectorXd>& ubA) noexcept {
  if (!set_up_ || g.size() != n_ || lb.size() != n_ || ub.size() != n_ || lbA.size() != m_ ||
      ubA.size() != m_) {
    return false;
  }
  g_ = g;
  lo_.head(n_) = lb;
  hi_.head(n_) = ub;
  if (m_ > 0) {
    lo_.tail(m_) = lbA;
    hi_.tail(m_) = ubA;
  }
  return true;
}

void DenseQpSolver::SetWarmStart(std::span<const ActiveSide> active_set) noexcept {
  warm_requested_ = false;
  if (!set_up_ || active_set.size() != warm_.size()) return;
  std::copy(active_set.begin(), active_set.end(), warm_.begin());
  warm_requested_ = true;
}

void DenseQpSolver::ShiftWarmStart(int stage_vars, int stage_rows) noexcept {
  warm_requested_ = false;
  if (!set_up_ || stage_vars < 0 || stage_vars > n_ || stage_rows < 0 || stage_rows > m_) return;
  auto shift = [&](int offset, int count, int stage) {
    for (int i = 0; i < count; ++i) {
      const int source = i + stage < count ? i + stage : i;
      warm_[offset + i] = active_set_[offset + source];
    }
  };
  shift(0, n_, stage_vars);
  shift(n_, m_, stage_rows);
  warm_requested_ = true;
}

void DenseQpSolver::SolveUnconstrained(Eigen::Ref<Eigen::VectorXd> z) const noexcept {
  z.noalias() = G_.leftCols(n_) * g_;
  z = -z;
}

double DenseQpSolver::RowDot(int k, const Eigen::VectorXd& z) const noexcept {
  if (k < n_) return z(k);
  const int j = k - n_;
  double s = 0.0;
  for (int p = row_start_[j]; p < row_start_[j + 1]; ++p) s += val_[p] * z(col_[p]);
  return s;
}

double DenseQpSolver::SchurEntry(int i, int k) const noexcept {
  if (i < n_) return G_(i, k);
  const int j = i - n_;
  double s = 0.0;
  for (int p = row_start_[j]; p < row_start_[j + 1]; ++p) s += val_[p] * G_(col_[p], k);
  return s;
}

void DenseQpSolver::ComputePrimal() noexcept {
  z_ = z_unc_;
  for (int p = 0; p < w_size_; ++p) z_.noalias() -= y_(p) * G_.col(w_index_[p]);
}

int DenseQpSolver::MostViolated(bool skip_working_set, double* violation,
                                std::int8_t* sign) noexcept {
  int best = -1;
  double worst = settings_.primal_tolerance;
  double largest = 0.0;
  auto consider = [&](int k, double v) {
    if (skip_working_set && position_[k] >= 0) return;
    const double below = lo_(k) - v;
    const double above = v - hi_(k);
    largest = std::max(largest, std::max(below, above));
    if (below > worst) {
      worst = below;
      best = k;
      *sign = -1;
    }
    if (above > worst) {
      worst = above;
      best = k;
      *sign = 1;
    }
  };
  for (int i = 0; i < n_; ++i) consider(i, z_(i));
  for (int j = 0; j < m_; ++j) consider(n_ + j, RowDot(n_ + j, z_));
  if (best >= 0 && lo_(best) == hi_(best)) *sign = 0;
  *violation = best >= 0 ? worst : 0.0;
  max_violation_ = largest;
  return best;
}

bool DenseQpSolver::TryAppend(int k, std::int8_t sign) noexcept {
  const int w = w_size_;
  for (int p = 0; p < w; ++p) column_(p) = SchurEntry(w_index_[p], k);
  const double diagonal = SchurEntry(k, k);
  const double d = chol_.ComputeNewRow(column_, diagonal, row_);
  if (w >= n_ || !(d > kDependentTolerance * diagonal)) return false;
  chol_.Append(row_, d);
  w_index_[w] = k;
  w_sign_[w] = sign;
  position_[k] = w;
  y_(w) = 0.0;
  ++w_size_;
  return true;
}

void DenseQpSolver::ClearWorkingSet() noexcept {
  for (int p = 0; p < w_size_; ++p) position_[w_index_[p]] = -1;
  w_size_ = 0;
  chol_.Clear();
}

std::int8_t DenseQpSolver::WarmSign(int c) const noexcept {
  if (warm_[c] == ActiveSide::kInactive) return kNotWanted;
  const bool upper = warm_[c] == ActiveSide::kUpper;
  if (std::isinf(upper ? hi_(c) : lo_(c))) return kNotWanted;
  if (lo_(c) == hi_(c)) return 0;
  return upper ? 1 : -1;
}

void DenseQpSolver::MoveToWarmSet() noexcept {
  // Hot start: keep the factor of the previous working set, remove what the warm set drops and
  // append what it adds; rebuild when most of the previous set goes.
  int kept = 0;
  for (int p = 0; p < w_size_; ++p) kept += WarmSign(w_index_[p]) != kNotWanted ? 1 : 0;
  if (2 * kept < w_size_) ClearWorkingSet();
  for (int p = w_size_ - 1; p >= 0; --p) {
    const std::int8_t s = WarmSign(w_index_[p]);
    if (s == kNotWanted) {
      RemoveFromWorkingSet(p);
    } else {
      w_sign_[p] = s;
    }
  }
  for (int c = 0; c < n_ + m_; ++c) {
    if (position_[c] >= 0) continue;
    const std::int8_t s = WarmSign(c);
    if (s != kNotWanted) TryAppend(c, s);
  }
  y_.head(w_size_).setZero();
}

void DenseQpSolver::RemoveFromWorkingSet(int position) noexcept {
  chol_.Remove(position);
  position_[w_index_[position]] = -1;
  for (int p = position; p + 1 < w_size_; ++p) {
    w_index_[p] = w_index_[p + 1];
    w_sign_[p] = w_sign_[p + 1];
    y_(p) = y_(p + 1);
    position_[w_index_[p]] = p;
  }
  --w_size_;
}

QpResult DenseQpSolver::Solve() noexcept {
  QpResult result;
  if (!set_up_) return result;
  const bool warm = warm_requested_;
  warm_requested_ = false;
  if (!warm) ClearWorkingSet();
  if ((lo_.array() > hi_.array()).any()) {
    ClearWorkingSet();
    z_unc_.setZero();
    FallbackOutputs(QpStatus::kInfeasible, &result);
    return result;
  }
  if (!g_.allFinite()) {
    ClearWorkingSet();
    z_unc_.setZero();
    FallbackOutputs(QpStatus::kNumericalError, &result);
    return result;
  }
  SolveUnconstrained(z_unc_);
  z_ = z_unc_;
  double violation = 0.0;
  std::int8_t sign = 0;
  int k = MostViolated(/*skip_working_set=*/false, &violation, &sign);
  if (k < 0) {
    ClearWorkingSet();
    FinishOutputs(QpStatus::kSolved, &result);
    return result;
  }

  bool need_subproblem = false;
  if (warm) {
    MoveToWarmSet();
    need_subproblem = w_size_ > 0;
    if (!need_subproblem) MostViolated(/*skip_working_set=*/true, &violation, &sign);
  }

  int iterations = 0;
  for (;;) {
    if (need_subproblem) {
      // Subproblem multipliers y* = M_W^-1 (C_W z_unc - b_W), then a step toward them.
      const int w = w_size_;
      for (int p = 0; p < w; ++p) {
        const int c = w_index_[p];
        y_star_(p) = RowDot(c, z_unc_) - (w_sign_[p] < 0 ? lo_(c) : hi_(c));
      }
      chol_.Solve(y_star_);
      double alpha = 1.0;
      int block = -1;
      for (int p = 0; p < w; ++p) {
        const double s = w_sign_[p];
        if (s == 0.0 || s * y_star_(p) >= 0.0) continue;
        const double t = s * y_(p) / (s * y_(p) - s * y_star_(p));
        if (t < alpha) {
          alpha = t;
          block = p;
        }
      }
      if (block >= 0) {
        if (iterations >= cap_) break;
        y_.head(w) += alpha * (y_star_.head(w) - y_.head(w));
        RemoveFromWorkingSet(block);
        ++iterations;
        continue;
      }
      y_.head(w) = y_star_.head(w);
      ComputePrimal();
      k = MostViolated(/*skip_working_set=*/true, &violation, &sign);
      if (k < 0) {
        result.iterations = iterations;
        FinishOutputs(QpStatus::kSolved, &result);
        return result;
      }
    }
    if (iterations >= cap_) break;
    need_subproblem = true;
    ++iterations;
    if (TryAppend(k, sign)) continue;

    // Row k depends on the working set: ray step y_W += t p_W, y_k = t dir along C'p = 0.
    const double dir = sign != 0 ? sign : (RowDot(k, z_) > hi_(k) ? 1.0 : -1.0);
    const int w = w_size_;
    column_.head(w) = row_.head(w);
    chol_.SolveTransposed(column_);
    column_.head(w) *= -dir;
    double t_min = std::numeric_limits<double>::infinity();
    int block = -1;
    for (int p = 0; p < w; ++p) {
      const double s = w_sign_[p];
      if (s == 0.0 || s * column_(p) >= 0.0) continue;
      const double t = s * y_(p) / (-s * column_(p));
      if (t < t_min) {
        t_min = t;
        block = p;
      }
    }
    if (block < 0) {
      result.iterations = iterations;
      FallbackOutputs(QpStatus::kInfeasible, &result);
      return result;
    }
    y_.head(w) += t_min * column_.head(w);
    RemoveFromWorkingSet(block);
    if (!TryAppend(k, sign)) {
      result.iterations = iterations;
      FallbackOutputs(QpStatus::kNumericalError, &result);
      return result;
    }
    y_(w_size_ - 1) = t_min * dir;
  }
  // Iteration cap: the current primal iterate, clipped to the box.
  ComputePrimal();
  result.iterations = iterations;
  FallbackOutputs(QpStatus::kMaxIterations, &result);
  return result;
}

void DenseQpSolver::FinishOutputs(QpStatus status, QpResult* result) noexcept {
  solution_ = z_;
  for (int p = 0; p < out_count_; ++p) {
    multipliers_(out_index_[p]) = 0.0;
    active_set_[out_index_[p]] = ActiveSide::kInactive;
  }
  out_count_ = w_size_;
  double objective = 0.5 * g_.dot(z_);
  for (int p = 0; p < w_size_; ++p) {
    const int c = w_index_[p];
    out_index_[p] = c;
    double y = y_(p);
    const std::int8_t s = w_sign_[p];
    if (s * y < 0.0) y = 0.0;
    multipliers_(c) = y;
    active_set_[c] = s > 0 || (s == 0 && y >= 0.0) ? ActiveSide::kUpper : ActiveSide::kLower;
    objective -= 0.5 * y_(p) * RowDot(c, z_);
  }
  result->status = status;
  result->objective = objective;
  result->active_constraints = w_size_;
  result->max_violation = max_violation_;
}

void DenseQpSolver::FallbackOutputs(QpStatus status, QpResult* result) noexcept {
  if (!z_.allFinite()) {
    if (z_unc_.allFinite()) {
      z_ = z_unc_;
    } else {
      z_.setZero();
    }
  }
  for (int i = 0; i < n_; ++i) {
    double v = std::min(std::max(z_(i), lo_(i)), hi_(i));
    z_(i) = std::isfinite(v) ? v : 0.0;
  }
  double worst = 0.0;
  for (int c = 0; c < n_ + m_; ++c) {
    const double v = RowDot(c, z_);
    worst = std::max({worst, lo_(c) - v, v - hi_(c)});
  }
  max_violation_ = worst;
  FinishOutputs(status, result);
  tmp_.noalias() = H_ * z_;
  result->objective = 0.5 * z_.dot(tmp_) + g_.dot(z_);
}

}  // namespace rigmpc
