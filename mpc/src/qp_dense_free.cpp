// The dense solver's free-variable form (qp_dense.hpp): on box QPs with most bounds active, the
// working set's subproblem on a Cholesky factor of H_FF, the free variables' Hessian block.
#include "rigmpc/mpc/qp_dense.hpp"

#include "qp_dense_constants.hpp"

namespace rigmpc {

using namespace dense_detail;


bool DenseQpSolver::WantsFree(int w) const noexcept {
  if (m_ > 0 || opt_.form == DenseForm::kDual) return false;
  return opt_.form == DenseForm::kFree || w > free_enter_;
}

bool DenseQpSolver::BuildFreeFactor() noexcept {
  f_size_ = 0;
  for (int i = 0; i < n_; ++i) {
    if (position_[i] >= 0) {
      f_position_[i] = -1;
      continue;
    }
    f_position_[i] = f_size_;
    f_index_[f_size_++] = i;
  }
  const int f = f_size_;
  const auto F = static_cast<std::size_t>(f);
  double* S = block_s_.data();
  for (int a = 0; a < f; ++a) {
    const double* h = H_.col(f_index_[a]).data();
    for (int b = 0; b <= a; ++b) S[static_cast<std::size_t>(a) * F + static_cast<std::size_t>(b)] = h[f_index_[b]];
  }
  free_chol_.Clear();
  if (f == 0) return true;
  return free_chol_.AppendBlock(nullptr, S, f, kDependentTolerance, nullptr, nullptr) == f;
}

bool DenseQpSolver::SwitchToFree() noexcept {
  // W stays; its Schur factor gives way to the factor of H_FF.
  chol_.Clear();
  free_form_ = true;
  ++stats_.form_switches;
  if (!BuildFreeFactor()) {
    breakdown_ = true;
    return false;
  }
  const double f = f_size_;
  budget_.ChargeFactorWork(f * f * f / 6.0 + f * f, 0.0, w_size_);
  return true;
}

void DenseQpSolver::AppendToWorkingSetList(int k, std::int8_t sign) noexcept {
  const int w = w_size_;
  w_index_[w] = k;
  w_sign_[w] = sign;
  position_[k] = w;
  y_(w) = 0.0;
  ++w_size_;
}

void DenseQpSolver::RemoveFromFree(int k) noexcept {
  const int q = f_position_[k];
  free_chol_.Remove(q);
  for (int p = q; p + 1 < f_size_; ++p) {
    f_index_[p] = f_index_[p + 1];
    f_position_[f_index_[p]] = p;
  }
  --f_size_;
  f_position_[k] = -1;
}

bool DenseQpSolver::AddToFree(int k) noexcept {
  const int f = f_size_;
  const double* h = H_.col(k).data();
  for (int q = 0; q < f; ++q) column_(q) = h[f_index_[q]];
  const double d = free_chol_.ComputeNewRow(column_, h[k], row_);
  if (!(d > kDependentTolerance * h[k])) {  // H_FF is a principal submatrix of H > 0: rounding only
    breakdown_ = true;
    return false;
  }
  free_chol_.Append(row_, d);
  f_index_[f] = k;
  f_position_[k] = f;
  ++f_size_;
  return true;
}

int DenseQpSolver::AppendListFree(int count) noexcept {
  // list_[0..count) join W: their rows leave the factor of H_FF one by one (a delete at free
  // position q rotates about 2 (f - q)^2 entries) or it is rebuilt, whichever is cheaper.
  double delete_cost = 0.0;
  for (int j = 0; j < count; ++j) {
    const double tail = static_cast<double>(f_size_ - f_position_[list_[j]]);
    delete_cost += 2.0 * tail * tail;
  }
  const double f_new = static_cast<double>(f_size_ - count);
  const bool rebuild = delete_cost > kRebuildWeight * (f_new * f_new * f_new / 6.0 + f_new * f_new);
  for (int j = 0; j < count; ++j) {
    AppendToWorkingSetList(list_[j], list_sign_[j]);
    if (!rebuild) RemoveFromFree(list_[j]);
  }
  if (rebuild && !BuildFreeFactor()) breakdown_ = true;
  return count;
}

bool DenseQpSolver::MoveToWarmSetFree() noexcept {
  // W := the warm set (index order). The factor of H_FF is kept (hot start) and moved to the new
  // F by deletes and appends, or rebuilt when that is cheaper (a region switch, a big change).
  int deletes = 0, appends = 0;
  double update_cost = 0.0;
  if (free_form_) {
    for (int c = 0; c < n_; ++c) {
      const bool want = want_[c] != kNotWanted;
      if (want && position_[c] < 0) {
        const double tail = static_cast<double>(f_size_ - f_position_[c]);
        update_cost += 2.0 * tail * tail;
        ++deletes;
      } else if (!want && position_[c] >= 0) {
        ++appends;
      }
    }
    const double f = static_cast<double>(f_size_ - deletes + appends);
    update_cost += appends * f * f;
    const bool rebuild = update_cost > kRebuildWeight * (f * f * f / 6.0 + f * f);
    if (!rebuild) {
      // Deletes first (the factor shrinks), then the appends.
      for (int c = 0; c < n_; ++c)
        if (want_[c] != kNotWanted && position_[c] < 0) RemoveFromFree(c);
      for (int p = 0; p < w_size_; ++p) position_[w_index_[p]] = -1;
      w_size_ = 0;
      for (int c = 0; c < n_; ++c) {
        const std::int8_t s = want_[c];
        if (s != kNotWanted) {
          AppendToWorkingSetList(c, s);
        } else if (f_position_[c] < 0 && !AddToFree(c)) {
          return false;
        }
      }
      stats_.warm_kept = w_size_ - deletes;
      stats_.warm_appends = deletes;
      stats_.warm_removals = appends;
      return true;
    }
  }
  for (int p = 0; p < w_size_; ++p) position_[w_index_[p]] = -1;
  w_size_ = 0;
  for (int c = 0; c < n_; ++c) {
    const std::int8_t s = want_[c];
    if (s != kNotWanted) AppendToWorkingSetList(c, s);
  }
  stats_.warm_appends = w_size_;
  if (!free_form_) ++stats_.form_switches;
  ++stats_.rebuilds;
  chol_.Clear();
  free_form_ = true;
  return BuildFreeFactor();
}

void DenseQpSolver::FreeSubproblem() noexcept {
  // z_W = b_W, H_FF z_F = -(g + H z_W)_F, y*_W = -(g + H z)_W; the primal goes to tmp_. Two
  // products with H (one with z_W, one with z_F's columns), so the work is two n x n passes.
  double* z = tmp_.data();
  tmp_.setZero();
  for (int p = 0; p < w_size_; ++p) {
    const int c = w_index_[p];
    z[c] = w_sign_[p] < 0 ? lo_(c) : hi_(c);
  }
  hz_.noalias() = H_ * tmp_;
  for (int q = 0; q < f_size_; ++q) {
    const int i = f_index_[q];
    rhs_(q) = -(g_(i) + hz_(i));
  }
  free_chol_.Solve(rhs_);
  for (int q = 0; q < f_size_; ++q) {
    const int i = f_index_[q];
    z[i] = rhs_(q);
    hz_ += rhs_(q) * H_.col(i);
  }
  for (int p = 0; p < w_size_; ++p) {
    const int c = w_index_[p];
    y_star_(p) = -(g_(c) + hz_(c));
  }
}

}  // namespace rigmpc
