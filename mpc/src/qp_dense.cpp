#include "rigmpc/mpc/qp_dense.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "qp_dense_constants.hpp"

namespace rigmpc {

using namespace dense_detail;

namespace {

// Fewer rows than this are appended one at a time: a block append's gathers and its small
// factorization cost more than it saves on a short chain (N = 20 closed loop: p99 2.93 -> 2.85 us,
// max 8.3 -> 7.5 us with 6 instead of 2; N = 50..200 the same within noise).
constexpr int kMinBlockAppend = 6;

// The free-variable form (qp_dense.hpp) above this fraction of n active bounds; a solve whose
// warm set has fewer than kFreeLeaveFraction n rows starts in the dual form (hysteresis, so that
// a factor kept from the last tick is not thrown away for a one-row difference). Measured on the
// N = 20 closed-loop sequence (bench/qp_bench.cpp DenseClosedLoop).
constexpr double kFreeEnterFraction = 0.6;
constexpr double kFreeLeaveFraction = 0.35;

}  // namespace

int DenseQpSolver::DefaultIterationCap(int n, int m) noexcept {
  // nnz(A) is not known here: two per row (the rate-limit rows); Setup() uses the actual count.
  return DenseWorkBudget::WorstCaseCap(n, m, 2 * m, kDefaultBudgetUs);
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
  u_.setZero(n_ + 1);
  list_.assign(static_cast<std::size_t>(n_ + m_), 0);
  violation_.assign(static_cast<std::size_t>(n_ + m_), 0.0);
  list_sign_.assign(static_cast<std::size_t>(n_ + m_), 0);
  block_c_.assign(static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_) + 4, 0.0);
  block_s_.assign(static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_) + 4, 0.0);
  block_r_.setZero(n_ + 1);
  column_.setZero(n_);
  row_.setZero(n_);
  warm_.assign(static_cast<std::size_t>(n_ + m_), ActiveSide::kInactive);
  want_.assign(static_cast<std::size_t>(n_ + m_), 0);
  warm_requested_ = false;
  out_index_.assign(static_cast<std::size_t>(n_), -1);
  out_count_ = 0;
  budget_.Configure(n_, m_, static_cast<int>(val_.size()), opt_.time_budget_us, settings_.max_iterations);
  free_chol_.Reserve(n_);
  f_index_.assign(static_cast<std::size_t>(n_), -1);
  f_position_.assign(static_cast<std::size_t>(n_), -1);
  f_size_ = 0;
  rhs_.setZero(n_);
  hz_.setZero(n_);
  free_form_ = false;
  set_free_thresholds(kFreeEnterFraction, kFreeLeaveFraction);
  stage_vars_ = m_ == 0 && qp.stage_vars > 0 && n_ % qp.stage_vars == 0 ? qp.stage_vars : 0;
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
  ShiftActiveSet(active_set_, n_, stage_vars, stage_rows, warm_);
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
  // z = z_unc - G_W y_W, four columns per pass over z (a quarter of the loads and stores of z).
  const int n = n_;
  double* z = z_.data();
  const double* zu = z_unc_.data();
  for (int i = 0; i < n; ++i) z[i] = zu[i];
  int p = 0;
  for (; p + 4 <= w_size_; p += 4) {
    const double y0 = y_(p), y1 = y_(p + 1), y2 = y_(p + 2), y3 = y_(p + 3);
    const double* c0 = G_.col(w_index_[p]).data();
    const double* c1 = G_.col(w_index_[p + 1]).data();
    const double* c2 = G_.col(w_index_[p + 2]).data();
    const double* c3 = G_.col(w_index_[p + 3]).data();
    for (int i = 0; i < n; ++i) z[i] -= (y0 * c0[i] + y1 * c1[i]) + (y2 * c2[i] + y3 * c3[i]);
  }
  for (; p < w_size_; ++p) {
    const double yp = y_(p);
    const double* c = G_.col(w_index_[p]).data();
    for (int i = 0; i < n; ++i) z[i] -= yp * c[i];
  }
}

int DenseQpSolver::MostViolated(bool skip_working_set, double* violation,
                                std::int8_t* sign) noexcept {
  // The bounds in one branch-free pass (vectorized), then the first index of the largest
  // violation (a compare-and-branch per entry, as before, mispredicted on the working set's
  // pattern). A NaN never wins: every comparison with it is false.
  const int n = n_;
  const double* z = z_.data();
  const double* lo = lo_.data();
  const double* hi = hi_.data();
  const int* position = position_.data();
  double* v = violation_.data();
  constexpr double kSkipped = -std::numeric_limits<double>::infinity();
  double largest = 0.0;
#pragma omp simd reduction(max : largest)
  for (int i = 0; i < n; ++i) {
    const double below = lo[i] - z[i], above = z[i] - hi[i];
    double vi = below > above ? below : above;
    vi = skip_working_set && position[i] >= 0 ? kSkipped : vi;
    v[i] = vi;
    largest = vi > largest ? vi : largest;
  }
  for (int j = 0; j < m_; ++j) {
    const int k = n + j;
    const double r = RowDot(k, z_);
    const double below = lo[k] - r, above = r - hi[k];
    double vk = below > above ? below : above;
    vk = skip_working_set && position[k] >= 0 ? kSkipped : vk;
    v[k] = vk;
    largest = vk > largest ? vk : largest;
  }
  max_violation_ = largest;
  *violation = 0.0;
  if (!(largest > settings_.primal_tolerance)) return -1;
  int best = 0;
  while (v[best] != largest) ++best;
  *violation = largest;
  const double at = best < n ? z[best] : RowDot(best, z_);
  *sign = lo[best] == hi[best] ? 0 : at > hi[best] ? 1 : -1;
  return best;
}

double DenseQpSolver::SubproblemRhs(int c, std::int8_t sign) const noexcept {
  return RowDot(c, z_unc_) - (sign < 0 ? lo_(c) : hi_(c));
}

bool DenseQpSolver::TryAppend(int k, std::int8_t sign) noexcept {
  if (!free_form_ && WantsFree(w_size_ + 1) && !SwitchToFree()) return false;
  if (free_form_) {
    if (k >= n_ || w_size_ >= n_) return false;
    AppendToWorkingSetList(k, sign);
    RemoveFromFree(k);
    return true;
  }
  const int w = w_size_;
  if (k < n_) {
    const double* gk = G_.col(k).data();  // bound rows: the Schur column is a column of H^-1
    for (int p = 0; p < w; ++p) {
      const int c = w_index_[p];
      column_(p) = c < n_ ? gk[c] : SchurEntry(c, k);
    }
  } else {
    for (int p = 0; p < w; ++p) column_(p) = SchurEntry(w_index_[p], k);
  }
  const double diagonal = SchurEntry(k, k);
  const double d = chol_.ComputeNewRow(column_, diagonal, row_);
  if (w >= n_ || !(d > kDependentTolerance * diagonal)) return false;
  chol_.Append(row_, d);
  // u = L^-1 r grows by one entry: u_w = (r_k - l'u) / sqrt(d).
  const double l_dot_u = w > 0 ? row_.head(w).dot(u_.head(w)) : 0.0;
  u_(w) = (SubproblemRhs(k, sign) - l_dot_u) / chol_.Diagonal(w);
  w_index_[w] = k;
  w_sign_[w] = sign;
  position_[k] = w;
  y_(w) = 0.0;
  ++w_size_;
  return true;
}

int DenseQpSolver::CollectViolated(const Eigen::VectorXd& z, int limit) noexcept {
  // Every constraint that z violates joins the working set with a zero multiplier.
  const double tol = settings_.primal_tolerance;
  limit = std::min(limit, n_ - w_size_);
  if (m_ == 0 && limit >= n_ - w_size_) {
    // Box QPs (the limit cannot bind: at most the n - |W| bounds outside W): a branch-free
    // compaction, every entry written and the count advanced by the test.
    const double* zp = z.data();
    const double* lo = lo_.data();
    const double* hi = hi_.data();
    int count = 0;
    for (int c = 0; c < n_; ++c) {
      const bool above = zp[c] > hi[c] + tol;
      const bool below = zp[c] < lo[c] - tol;
      list_[count] = c;
      list_sign_[count] = static_cast<std::int8_t>(lo[c] == hi[c] ? 0 : above ? 1 : -1);
      count += (above || below) && position_[c] < 0 ? 1 : 0;
    }
    return count;
  }
  int count = 0;
  for (int c = 0; c < n_ + m_ && count < limit; ++c) {
    if (position_[c] >= 0) continue;
    const double v = RowDot(c, z);
    std::int8_t sign;
    if (v > hi_(c) + tol) {
      sign = 1;
    } else if (v < lo_(c) - tol) {
      sign = -1;
    } else {
      continue;
    }
    if (lo_(c) == hi_(c)) sign = 0;
    list_[count] = c;
    list_sign_[count] = sign;
    ++count;
  }
  return count;
}

int DenseQpSolver::AppendList(int count) noexcept {
  // list_[0..count): constraints to append (not in W). kMinBlockAppend or more go in one block
  // append, fewer one at a time.
  if (count <= 0) return 0;
  if (!free_form_ && WantsFree(w_size_ + count)) {
    // Straight into the free form: W grows first, then one factor of the remaining H_FF.
    for (int j = 0; j < count; ++j) AppendToWorkingSetList(list_[j], list_sign_[j]);
    if (!SwitchToFree()) breakdown_ = true;
    return count;
  }
  if (free_form_) return AppendListFree(count);
  int added = 0, next = 0;
  if (count >= kMinBlockAppend && w_size_ + count <= n_) {
    const int w = w_size_;
    const auto b = static_cast<std::size_t>(count);
    for (int p = 0; p < w; ++p) {
      const int c = w_index_[p];
      double* row = block_c_.data() + static_cast<std::size_t>(p) * b;
      for (int j = 0; j < count; ++j) {
        const int k = list_[j];
        row[j] = c < n_ && k < n_ ? G_(c, k) : SchurEntry(c, k);
      }
    }
    for (int j = 0; j < count; ++j) {
      const int kj = list_[j];
      double* row = block_s_.data() + static_cast<std::size_t>(j) * b;
      for (int l = 0; l <= j; ++l) {
        const int kl = list_[l];
        row[l] = kj < n_ && kl < n_ ? G_(kj, kl) : SchurEntry(kj, kl);
      }
      block_r_(j) = SubproblemRhs(kj, list_sign_[j]);
    }
    const int done = chol_.AppendBlock(block_c_.data(), block_s_.data(), count, kDependentTolerance,
                                       u_.data(), block_r_.data());
    for (int j = 0; j < done; ++j) {
      const int p = w_size_ + j;
      w_index_[p] = list_[j];
      w_sign_[p] = list_sign_[j];
      position_[list_[j]] = p;
      y_(p) = 0.0;
    }
    w_size_ += done;
    added = done;
    next = done;
  }
  for (int j = next; j < count; ++j) added += TryAppend(list_[j], list_sign_[j]) ? 1 : 0;
  return added;
}

void DenseQpSolver::SeedViolated() noexcept {
  // Every constraint that z_unc violates joins the working set with a zero multiplier: y = 0 is
  // dual feasible for any working set, so this is a warm start like any other (the iterations
  // remove what does not belong), and on a large transient it replaces one iteration per
  // constraint by one block append.
  stats_.seeded = AppendList(CollectViolated(z_unc_, n_ - w_size_));
}

void DenseQpSolver::ClearWorkingSet() noexcept {
  for (int p = 0; p < w_size_; ++p) position_[w_index_[p]] = -1;
  w_size_ = 0;
  chol_.Clear();
  free_form_ = false;
  free_chol_.Clear();
  f_size_ = 0;
}

int DenseQpSolver::FillWarmSigns() noexcept {
  // want_[c]: the working-set sign the warm set asks for (kNotWanted: not in it, or its side has
  // no bound), for every constraint at once and branch-free; returns how many bounds it holds.
  const int total = n_ + m_;
  int bounds = 0;
  for (int c = 0; c < total; ++c) {
    const ActiveSide side = warm_[c];
    const bool upper = side == ActiveSide::kUpper;
    const double bound = upper ? hi_(c) : lo_(c);
    const bool wanted = side != ActiveSide::kInactive && std::abs(bound) < std::numeric_limits<double>::infinity();
    const std::int8_t sign = lo_(c) == hi_(c) ? 0 : upper ? 1 : -1;
    want_[c] = wanted ? sign : kNotWanted;
    bounds += wanted && c < n_ ? 1 : 0;
  }
  return bounds;
}

void DenseQpSolver::MoveToWarmSet() noexcept {
  const int seed = FillWarmSigns();
  // Box QPs whose warm set holds most bounds: the free form (hysteresis on the form kept).
  if (m_ == 0 && opt_.form != DenseForm::kDual) {
    const bool free = opt_.form == DenseForm::kFree || (free_form_ ? seed >= free_leave_ : seed > free_enter_);
    if (free) {
      if (MoveToWarmSetFree()) {
        y_.head(w_size_).setZero();
        return;
      }
      breakdown_ = true;
      return;
    }
    if (free_form_) ClearWorkingSet();
  }
  // Hot start: keep the factor of the previous working set, remove what the warm set drops and
  // append what it adds; rebuild when most of the previous set goes.
  // Keep or rebuild, whichever is cheaper: deleting position p costs about (w - p)^2 rotated
  // entries, rebuilding the kept rows one block append of about kept^3 / 6 multiply-adds.
  int kept = 0;
  double delete_cost = 0.0;
  for (int p = 0; p < w_size_; ++p) {
    if (want_[w_index_[p]] != kNotWanted) {
      ++kept;
    } else {
      const double tail = static_cast<double>(w_size_ - p);
      delete_cost += 2.0 * tail * tail;
    }
  }
  const double rebuild_cost = static_cast<double>(kept) * kept * kept / 6.0 + static_cast<double>(kept) * kept;
  if (kept < w_size_ && delete_cost > kRebuildWeight * rebuild_cost) {
    ClearWorkingSet();
    ++stats_.rebuilds;
  }
  for (int p = w_size_ - 1; p >= 0; --p) {
    const std::int8_t s = want_[w_index_[p]];
    if (s == kNotWanted) {
      RemoveFromWorkingSet(p);
      ++stats_.warm_removals;
    } else {
      w_sign_[p] = s;
    }
  }
  stats_.warm_kept = w_size_;
  // u = L^-1 r for the kept rows (r changed with z_unc and the bounds); appends extend it.
  for (int p = 0; p < w_size_; ++p) u_(p) = SubproblemRhs(w_index_[p], w_sign_[p]);
  chol_.SolveForward(u_);
  int count = 0;
  for (int c = 0; c < n_ + m_ && count < n_; ++c) {
    if (position_[c] >= 0) continue;
    const std::int8_t s = want_[c];
    if (s == kNotWanted) continue;
    list_[count] = c;
    list_sign_[count] = s;
    ++count;
  }
  stats_.warm_appends = AppendList(count);
  y_.head(w_size_).setZero();
}

bool DenseQpSolver::SolvedSaturated() noexcept {
  // Every channel's stage-0 move beyond a bound: z = that bound at every stage (qp_dense.hpp).
  const int sv = stage_vars_;
  const double tol = settings_.primal_tolerance;
  for (int c = 0; c < sv; ++c) {
    const bool above = z_unc_(c) > hi_(c) + tol, below = z_unc_(c) < lo_(c) - tol;
    if (!above && !below) return false;
    w_sign_[c] = above ? 1 : -1;
  }
  for (int i = 0; i < n_; ++i) {
    const std::int8_t s = w_sign_[i % sv];
    const double bound = s > 0 ? hi_(i) : lo_(i);
    if (!std::isfinite(bound) || lo_(i) == hi_(i)) return false;
    tmp_(i) = bound;
  }
  hz_.noalias() = H_ * tmp_;
  bool optimal = true;
  for (int i = 0; i < n_; ++i) {
    const double y = -(g_(i) + hz_(i));
    y_(i) = y;
    optimal = optimal && w_sign_[i % sv] * y >= 0.0;
  }
  if (!optimal) return false;
  // W = every bound, F empty: the free form's (empty) factor, so the next tick hot-starts from it.
  ClearWorkingSet();
  for (int i = 0; i < n_; ++i) {
    w_index_[i] = i;
    w_sign_[i] = w_sign_[i % sv];
    position_[i] = i;
    f_position_[i] = -1;
  }
  w_size_ = n_;
  free_form_ = true;
  z_ = tmp_;
  stats_.saturated = 1;
  return true;
}

void DenseQpSolver::RemoveFromWorkingSet(int position) noexcept {
  const int c = w_index_[position];
  if (!free_form_) chol_.Remove(position, u_.data());
  position_[c] = -1;
  for (int p = position; p + 1 < w_size_; ++p) {
    w_index_[p] = w_index_[p + 1];
    w_sign_[p] = w_sign_[p + 1];
    y_(p) = y_(p + 1);
    position_[w_index_[p]] = p;
  }
  --w_size_;
  if (free_form_) AddToFree(c);
}

bool DenseQpSolver::RejectInputs(QpResult* result) noexcept {
  const bool crossed = (lo_.array() > hi_.array()).any();
  if (!crossed && g_.allFinite()) return false;
  ClearWorkingSet();
  z_unc_.setZero();
  FallbackOutputs(crossed ? QpStatus::kInfeasible : QpStatus::kNumericalError, result);
  return true;
}

void DenseQpSolver::ChargeWarmStart() noexcept {
  // The warm start's changes are charged too (not limited: at most n appends).
  // The warm start's factor work: growing the factor from `kept` to w rows is (w^3 - kept^3) / 6
  // multiply-adds (block or single appends alike) plus the gathered Schur entries; a deletion
  // about 2 w^2. The first subproblem and the kept rows' forward substitution
  // are two more changes.
  // In the free form the factor is H_FF's: a rebuild is f^3 / 6 (SwitchToFree charged its own),
  // each delete or append about 2 f^2.
  if (w_size_ == 0) return;
  const double w = w_size_, kept = stats_.warm_kept, f = f_size_;
  const double changes = stats_.warm_appends + stats_.warm_removals;
  const double fmas = !free_form_ ? (w * w * w - kept * kept * kept) / 6.0 + (w - kept) * (w + n_) +
                                        2.0 * w * w * stats_.warm_removals
                      : stats_.rebuilds > 0 ? f * f * f / 6.0 + f * f
                                            : changes * 2.0 * (f + 1.0) * (f + 1.0);
  budget_.ChargeFactorWork(fmas, 2.0, w_size_);
}

DenseQpSolver::SubproblemStep DenseQpSolver::StepToSubproblem(int iterations) noexcept {
  // Subproblem multipliers y* = M_W^-1 (C_W z_unc - b_W), then a step toward them.
  // u = L^-1 r is kept up to date by every append and removal: one back substitution (the
  // free form solves with H_FF instead).
  const int w = w_size_;
  if (free_form_) {
    FreeSubproblem();
  } else {
    y_star_.head(w) = u_.head(w);
    chol_.SolveTransposed(y_star_);
  }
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
    if (budget_.Afford(iterations, 1, w_size_) < 1) return SubproblemStep::kCapped;
    y_.head(w) += alpha * (y_star_.head(w) - y_.head(w));
    RemoveFromWorkingSet(block);
    ++stats_.removals;
    return SubproblemStep::kRemoved;
  }
  y_.head(w) = y_star_.head(w);
  if (free_form_) {
    z_ = tmp_;
  } else {
    ComputePrimal();
  }
  ++stats_.subproblems;
  return SubproblemStep::kReached;
}

int DenseQpSolver::AppendBatch(int iterations) noexcept {
  // Several violated constraints at once (a bounded number of rounds, then one at a time, so the
  // usual termination argument applies from there on).
  const int count = CollectViolated(z_, n_ - w_size_);
  const int afford = count > 1 ? budget_.Afford(iterations, count, w_size_) : 0;
  const int added = afford > 1 ? AppendList(afford) : 0;
  // Refund what was charged and not appended (dependent rows, or a single one that the
  // one-at-a-time path charges again), at the smallest cost it was charged at.
  budget_.Refund(afford - added, w_size_ + 1);
  if (added > 0) {
    ++stats_.batch_rounds;
    stats_.appends += added;
  }
  return added;
}

bool DenseQpSolver::RayStep(int k, std::int8_t sign, QpStatus* failure) noexcept {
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
    *failure = QpStatus::kInfeasible;
    return false;
  }
  y_.head(w) += t_min * column_.head(w);
  RemoveFromWorkingSet(block);
  if (!TryAppend(k, sign)) {
    *failure = QpStatus::kNumericalError;
    return false;
  }
  y_(w_size_ - 1) = t_min * dir;
  return true;
}

QpResult DenseQpSolver::Solve() noexcept {
  QpResult result;
  stats_ = DenseSolveStats{};
  if (!set_up_) return result;
  budget_.Start(opt_.time_budget_us);
  breakdown_ = false;
  const bool warm = warm_requested_;
  warm_requested_ = false;
  if (!warm) ClearWorkingSet();
  if (RejectInputs(&result)) return result;
  SolveUnconstrained(z_unc_);
  z_ = z_unc_;
  double violation = 0.0;
  std::int8_t sign = 0;
  const int k = MostViolated(/*skip_working_set=*/false, &violation, &sign);
  if (k < 0) {
    ClearWorkingSet();
    FinishOutputs(QpStatus::kSolved, &result);
    return result;
  }
  if (warm) MoveToWarmSet();
  if (stage_vars_ > 0 && w_size_ == 0 && SolvedSaturated()) {
    max_violation_ = 0.0;  // z is on the bounds
    FinishOutputs(QpStatus::kSolved, &result);
    return result;
  }
  if (m_ == 0 && opt_.seed_violated && (opt_.seed_always || w_size_ == 0)) SeedViolated();
  ChargeWarmStart();
  // With a working set the first step is its subproblem; without one, k is the first append.
  const bool seeded = w_size_ > 0;
  if (warm && !seeded) MostViolated(/*skip_working_set=*/true, &violation, &sign);

  int iterations = 0;
  const QpStatus status = Iterate(k, sign, seeded, &iterations);
  result.iterations = iterations;
  if (status == QpStatus::kSolved) {
    FinishOutputs(status, &result);
    return result;
  }
  // At the cap: the current primal iterate, clipped to the box.
  if (status == QpStatus::kMaxIterations) ComputePrimal();
  FallbackOutputs(status, &result);
  return result;
}

QpStatus DenseQpSolver::Iterate(int k, std::int8_t sign, bool need_subproblem, int* iterations) noexcept {
  // Batches pay off on box QPs; with general rows (rate limits, soft limits: many rows depend on
  // the bounds) they were measured to add changes (tests/qp random family): one at a time there.
  const bool batches = m_ == 0 && opt_.batch_rounds > 0;
  int& done = *iterations;
  double violation = 0.0;
  for (;;) {
    if (breakdown_) return QpStatus::kNumericalError;
    if (need_subproblem) {
      const SubproblemStep step = StepToSubproblem(done);
      if (step == SubproblemStep::kCapped) return QpStatus::kMaxIterations;
      if (step == SubproblemStep::kRemoved) {
        ++done;
        continue;
      }
      k = MostViolated(/*skip_working_set=*/true, &violation, &sign);
      if (k < 0) return QpStatus::kSolved;
      if (batches && stats_.batch_rounds < opt_.batch_rounds) {
        if (const int added = AppendBatch(done); added > 0) {
          done += added;
          continue;
        }
      }
    }
    if (budget_.Afford(done, 1, w_size_) < 1) return QpStatus::kMaxIterations;
    need_subproblem = true;
    ++done;
    if (TryAppend(k, sign)) {
      ++stats_.appends;
      continue;
    }
    ++stats_.dependent;
    if (free_form_) {  // a free variable never depends on W (H_FF > 0): rounding trouble
      breakdown_ = true;
      continue;
    }
    if (QpStatus failure{}; !RayStep(k, sign, &failure)) return failure;
  }
}

void DenseQpSolver::FinishOutputs(QpStatus status, QpResult* result) noexcept {
  stats_.working_set = w_size_;
  stats_.free_form = free_form_ ? 1 : 0;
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
