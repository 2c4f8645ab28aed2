// The sparse interior-point backend (qp_sparse.hpp): Mehrotra predictor-corrector on a
// quasi-definite KKT system factored by SuiteSparse LDL.
#include "rigmpc/mpc/qp_sparse.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>

extern "C" {
#include <amd.h>
#include <ldl.h>
}

namespace rigmpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPrimalReg = 1e-10;   // rho on the H block
constexpr double kDualReg = 1e-9;      // delta on the equality rows
constexpr double kFreeRowW = 1e30;     // W of a row with no finite side (its multiplier stays 0)
constexpr double kFractionToBoundary = 0.995;
constexpr int kRefinementSteps = 3;
constexpr double kRefinementTolerance = 1e-9;
// Warm start: slacks at least kWarmFloor, multipliers at least kWarmMu / slack (the shifted
// iterate near the central path at mu ~ kWarmMu instead of on the boundary). Tuned on the
// closed-loop sequences: 5 iterations median at N = 1000 (12 cold).
constexpr double kWarmFloor = 1e-2;
constexpr double kWarmMu = 1e-4;

void CheckVector(const Eigen::VectorXd& v, Eigen::Index size, const char* field) {
  if (v.size() != size) {
    throw std::invalid_argument(std::string("SparseQpData.") + field + " has size " +
                                std::to_string(v.size()) + ", expected " + std::to_string(size));
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isnan(v(i))) {
      throw std::invalid_argument(std::string("SparseQpData.") + field + "(" + std::to_string(i) +
                                  ") is NaN");
    }
  }
}

bool AllFinite(const Eigen::SparseMatrix<double>& m) {
  for (int k = 0; k < m.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(m, k); it; ++it)
      if (!std::isfinite(it.value())) return false;
  return true;
}

}  // namespace

void ValidateSparseQpData(const SparseQpData& qp) {
  const Eigen::Index n = qp.H.rows();
  if (n == 0) throw std::invalid_argument("SparseQpData.H is empty: the QP needs n >= 1 variables");
  if (qp.H.cols() != n) throw std::invalid_argument("SparseQpData.H is not square");
  if (!AllFinite(qp.H)) throw std::invalid_argument("SparseQpData.H has non-finite entries");
  CheckVector(qp.g, n, "g");
  if (!qp.g.allFinite()) throw std::invalid_argument("SparseQpData.g has non-finite entries");
  CheckVector(qp.lb, n, "lb");
  CheckVector(qp.ub, n, "ub");
  const Eigen::Index m = qp.A.rows();
  if (m > 0 && qp.A.cols() != n) {
    throw std::invalid_argument("SparseQpData.A has " + std::to_string(qp.A.cols()) +
                                " columns, expected " + std::to_string(n));
  }
  if (!AllFinite(qp.A)) throw std::invalid_argument("SparseQpData.A has non-finite entries");
  CheckVector(qp.lbA, m, "lbA");
  CheckVector(qp.ubA, m, "ubA");
}

SparseQpData ToSparse(const QpData& qp) {
  SparseQpData s;
  s.H = qp.H.sparseView(1.0, 0.0);
  s.g = qp.g;
  s.lb = qp.lb;
  s.ub = qp.ub;
  if (qp.A.rows() > 0) {
    s.A = qp.A.sparseView(1.0, 0.0);
  } else {
    s.A.resize(0, qp.H.rows());
  }
  s.lbA = qp.lbA;
  s.ubA = qp.ubA;
  return s;
}

double SparseQpObjective(const SparseQpData& qp, const Eigen::VectorXd& z) {
  double quad = 0.0;
  for (int j = 0; j < qp.H.outerSize(); ++j)
    for (Eigen::SparseMatrix<double>::InnerIterator it(qp.H, j); it; ++it) {
      const auto i = it.row();
      if (i == j) quad += 0.5 * it.value() * z(i) * z(i);
      else if (i < j) quad += it.value() * z(i) * z(j);
    }
  return quad + qp.g.dot(z);
}

void SparseQpSolver::Setup(const QpData& qp) {
  ValidateQpData(qp);
  Setup(ToSparse(qp));
}

void SparseQpSolver::Setup(const SparseQpData& qp) {
  ValidateSparseQpData(qp);
  set_up_ = false;
  n_ = static_cast<int>(qp.H.rows());
  m_ = static_cast<int>(qp.A.rows());
  nc_ = n_ + m_;

  // H's upper triangle by columns, every diagonal entry present (last in its column).
  h_col_.assign(static_cast<std::size_t>(n_) + 1, 0);
  h_row_.clear();
  h_val_.clear();
  {
    Eigen::SparseMatrix<double> H = qp.H;
    H.makeCompressed();
    for (int j = 0; j < n_; ++j) {
      double diag = 0.0;
      for (Eigen::SparseMatrix<double>::InnerIterator it(H, j); it; ++it) {
        const int i = static_cast<int>(it.row());
        if (i < j) {
          h_row_.push_back(i);
          h_val_.push_back(it.value());
        } else if (i == j) {
          diag += it.value();
        }
      }
      h_row_.push_back(j);
      h_val_.push_back(diag);
      h_col_[static_cast<std::size_t>(j) + 1] = static_cast<int>(h_row_.size());
    }
  }
  // A by rows.
  a_start_.assign(static_cast<std::size_t>(m_) + 1, 0);
  a_col_.clear();
  a_val_.clear();
  if (m_ > 0) {
    Eigen::SparseMatrix<double, Eigen::RowMajor> A = qp.A;
    A.makeCompressed();
    for (int j = 0; j < m_; ++j) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, j); it; ++it) {
        if (it.value() == 0.0) continue;
        a_col_.push_back(static_cast<int>(it.col()));
        a_val_.push_back(it.value());
      }
      a_start_[static_cast<std::size_t>(j) + 1] = static_cast<int>(a_col_.size());
    }
  }
  g_ = qp.g;
  lo_.resize(nc_);
  hi_.resize(nc_);
  lo_ << qp.lb, qp.lbA;
  hi_ << qp.ub, qp.ubA;

  // Slots: every general row; the bounds fixed at Setup (an interior point needs them as rows).
  slot_constraint_.clear();
  slot_of_.assign(static_cast<std::size_t>(nc_), -1);
  for (int k = 0; k < n_; ++k) {
    if (std::isfinite(lo_(k)) && lo_(k) == hi_(k)) {
      slot_of_[static_cast<std::size_t>(k)] = static_cast<int>(slot_constraint_.size());
      slot_constraint_.push_back(k);
    }
  }
  for (int j = 0; j < m_; ++j) {
    slot_of_[static_cast<std::size_t>(n_ + j)] = static_cast<int>(slot_constraint_.size());
    slot_constraint_.push_back(n_ + j);
  }
  nk_ = n_ + static_cast<int>(slot_constraint_.size());

  // The KKT pattern (upper triangle, original ordering) as entries (row, col, fixed value).
  struct Entry {
    int row, col;
    double value;
  };
  std::vector<Entry> entries;
  entries.reserve(h_val_.size() + a_val_.size() + static_cast<std::size_t>(nk_));
  for (int j = 0; j < n_; ++j)
    for (int p = h_col_[static_cast<std::size_t>(j)]; p < h_col_[static_cast<std::size_t>(j) + 1]; ++p)
      entries.push_back({h_row_[static_cast<std::size_t>(p)], j, h_val_[static_cast<std::size_t>(p)]});
  for (int s = 0; s < nk_ - n_; ++s) {
    const int c = slot_constraint_[static_cast<std::size_t>(s)];
    const int col = n_ + s;
    if (c < n_) {
      entries.push_back({c, col, 1.0});
    } else {
      const auto j = static_cast<std::size_t>(c - n_);
      for (int p = a_start_[j]; p < a_start_[j + 1]; ++p)
        entries.push_back({a_col_[static_cast<std::size_t>(p)], col, a_val_[static_cast<std::size_t>(p)]});
    }
    entries.push_back({col, col, 0.0});
  }
  // AMD on the original pattern.
  {
    std::vector<int> ap(static_cast<std::size_t>(nk_) + 1, 0), ai;
    std::vector<Entry> by_col = entries;
    std::stable_sort(by_col.begin(), by_col.end(), [](const Entry& a, const Entry& b) {
      return std::tie(a.col, a.row) < std::tie(b.col, b.row);
    });
    ai.reserve(by_col.size());
    for (const Entry& e : by_col) {
      ai.push_back(e.row);
      ++ap[static_cast<std::size_t>(e.col) + 1];
    }
    for (int j = 0; j < nk_; ++j) ap[static_cast<std::size_t>(j) + 1] += ap[static_cast<std::size_t>(j)];
    perm_.assign(static_cast<std::size_t>(nk_), 0);
    const int status = amd_order(nk_, ap.data(), ai.data(), perm_.data(), nullptr, nullptr);
    if (status != AMD_OK && status != AMD_OK_BUT_JUMBLED)
      throw std::runtime_error("SparseQpSolver: AMD ordering failed (" + std::to_string(status) + ")");
  }
  pinv_.assign(static_cast<std::size_t>(nk_), 0);
  for (int k = 0; k < nk_; ++k) pinv_[static_cast<std::size_t>(perm_[static_cast<std::size_t>(k)])] = k;

  // The permuted upper triangle, by columns.
  std::vector<Entry> permuted;
  permuted.reserve(entries.size());
  for (const Entry& e : entries) {
    const int pi = pinv_[static_cast<std::size_t>(e.row)], pj = pinv_[static_cast<std::size_t>(e.col)];
    permuted.push_back({std::min(pi, pj), std::max(pi, pj), e.value});
  }
  std::sort(permuted.begin(), permuted.end(), [](const Entry& a, const Entry& b) {
    return std::tie(a.col, a.row) < std::tie(b.col, b.row);
  });
  k_col_.assign(static_cast<std::size_t>(nk_) + 1, 0);
  k_row_.clear();
  k_val_.clear();
  diag_pos_.assign(static_cast<std::size_t>(nk_), -1);
  for (const Entry& e : permuted) {
    if (e.row == e.col) diag_pos_[static_cast<std::size_t>(perm_[static_cast<std::size_t>(e.col)])] =
        static_cast<int>(k_row_.size());
    k_row_.push_back(e.row);
    k_val_.push_back(e.value);
    ++k_col_[static_cast<std::size_t>(e.col) + 1];
  }
  for (int j = 0; j < nk_; ++j) k_col_[static_cast<std::size_t>(j) + 1] += k_col_[static_cast<std::size_t>(j)];
  k_base_ = k_val_;

  // Symbolic analysis, once.
  const auto nk = static_cast<std::size_t>(nk_);
  lp_.assign(nk + 1, 0);
  parent_.assign(nk, 0);
  lnz_.assign(nk, 0);
  flag_.assign(nk, 0);
  pattern_.assign(nk, 0);
  ldl_symbolic(nk_, k_col_.data(), k_row_.data(), lp_.data(), parent_.data(), lnz_.data(),
               flag_.data(), nullptr, nullptr);
  li_.assign(static_cast<std::size_t>(std::max(lp_[nk], 1)), 0);
  lx_.assign(static_cast<std::size_t>(std::max(lp_[nk], 1)), 0.0);
  d_.assign(nk, 0.0);
  inv_d_.assign(nk, 0.0);
  y_work_.assign(nk, 0.0);
  // The rest of the symbolic work, once: ldl_numeric finds the nonzero pattern of each row of L
  // (by walking the elimination tree from the row's entries) at every call; the pattern is that of
  // the matrix, so record it here, in ldl_numeric's order, with each entry's position in L
  // (ldl_numeric puts L(k, i) at the next free place of column i, rows ascending), and L's row
  // indices. Factor() then replays ldl_numeric's arithmetic only.
  sched_start_.assign(nk + 1, 0);
  sched_col_.clear();
  sched_pos_.clear();
  {
    std::vector<int> used(nk, 0);
    for (int k = 0; k < nk_; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      int top = nk_;
      flag_[kk] = k;
      for (int p = k_col_[kk]; p < k_col_[kk + 1]; ++p) {
        int i = k_row_[static_cast<std::size_t>(p)];
        if (i > k) continue;
        int len = 0;
        for (; flag_[static_cast<std::size_t>(i)] != k; i = parent_[static_cast<std::size_t>(i)]) {
          pattern_[static_cast<std::size_t>(len++)] = i;
          flag_[static_cast<std::size_t>(i)] = k;
        }
        while (len > 0) pattern_[static_cast<std::size_t>(--top)] = pattern_[static_cast<std::size_t>(--len)];
      }
      for (; top < nk_; ++top) {
        const auto i = static_cast<std::size_t>(pattern_[static_cast<std::size_t>(top)]);
        const int pos = lp_[i] + used[i]++;
        sched_col_.push_back(static_cast<int>(i));
        sched_pos_.push_back(pos);
        li_[static_cast<std::size_t>(pos)] = k;
      }
      sched_start_[kk + 1] = static_cast<int>(sched_col_.size());
    }
    for (int k = 0; k < nk_; ++k)
      if (used[static_cast<std::size_t>(k)] != lnz_[static_cast<std::size_t>(k)])
        throw std::logic_error("SparseQpSolver: the recorded factor pattern disagrees with ldl_symbolic");
  }
  w_diag_.setZero(nk_);

  const auto nc = static_cast<std::size_t>(nc_);
  has_l_.assign(nc, 0);
  has_u_.assign(nc, 0);
  is_eq_.assign(nc, 0);
  side_l_.assign(nc, -1);
  side_u_.assign(nc, -1);
  side_c_.assign(2 * nc, 0);
  eq_c_.assign(nc, 0);
  ns_ = neq_ = 0;
  for (Eigen::VectorXd* v : {&side_sig_, &side_b_, &t_, &lam_, &dt_, &dlam_, &rps_, &rcs_, &its_, &paff_})
    v->setZero(2 * nc_);
  for (Eigen::VectorXd* v : {&l_eff_, &u_eff_, &y_, &cz_, &tl_, &tu_, &ll_, &lu_, &dy_, &e_, &dd_, &corr_,
                             &ymult_, &prev_tl_, &prev_tu_, &prev_ll_, &prev_lu_, &prev_y_}) {
    v->setZero(nc_);
  }
  for (Eigen::VectorXd* v : {&z_, &rd_, &dz_, &tmp_n_, &prev_z_}) v->setZero(n_);
  for (Eigen::VectorXd* v : {&rhs_, &sol_, &res_, &tmp_k_, &perm_x_, &true_diag_}) v->setZero(nk_);
  have_prev_ = false;
  warm_requested_ = false;

  ResizeOutputs({n_, m_});
  set_up_ = true;
}
bool SparseQpSolver::UpdateVectors(const Eigen::Ref<const Eigen::VectorXd>& g,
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

void SparseQpSolver::HTimes(const Eigen::VectorXd& z, Eigen::VectorXd& out) const noexcept {
  out.setZero();
  for (int j = 0; j < n_; ++j) {
    for (int p = h_col_[static_cast<std::size_t>(j)]; p < h_col_[static_cast<std::size_t>(j) + 1]; ++p) {
      const int i = h_row_[static_cast<std::size_t>(p)];
      const double v = h_val_[static_cast<std::size_t>(p)];
      out(i) += v * z(j);
      if (i != j) out(j) += v * z(i);
    }
  }
}

void SparseQpSolver::ConstraintValues(const Eigen::VectorXd& z, Eigen::VectorXd& out) const noexcept {
  out.head(n_) = z;
  for (int j = 0; j < m_; ++j) {
    double s = 0.0;
    for (int p = a_start_[static_cast<std::size_t>(j)]; p < a_start_[static_cast<std::size_t>(j) + 1]; ++p)
      s += a_val_[static_cast<std::size_t>(p)] * z(a_col_[static_cast<std::size_t>(p)]);
    out(n_ + j) = s;
  }
}

void SparseQpSolver::AddCTranspose(const Eigen::VectorXd& y, Eigen::VectorXd& out) const noexcept {
  out += y.head(n_);
  for (int j = 0; j < m_; ++j) {
    const double yj = y(n_ + j);
    if (yj == 0.0) continue;
    for (int p = a_start_[static_cast<std::size_t>(j)]; p < a_start_[static_cast<std::size_t>(j) + 1]; ++p)
      out(a_col_[static_cast<std::size_t>(p)]) += a_val_[static_cast<std::size_t>(p)] * yj;
  }
}

void SparseQpSolver::Factor() noexcept {
  // D per constraint from its sides' slacks and multipliers; 1/t per side (reused by both
  // directions of the iteration).
  const double* t = t_.data();
  const double* lam = lam_.data();
  const int* sl = side_l_.data();
  const int* su = side_u_.data();
  double* it = its_.data();
  double* dd = dd_.data();
  for (int c = 0; c < nc_; ++c) {
    double d = 0.0;
    if (const int q = sl[c]; q >= 0) {
      it[q] = 1.0 / t[q];
      d += lam[q] * it[q];
    }
    if (const int q = su[c]; q >= 0) {
      it[q] = 1.0 / t[q];
      d += lam[q] * it[q];
    }
    dd[c] = d;
  }
  for (int k = 0; k < n_; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const double h = h_val_[static_cast<std::size_t>(h_col_[kk + 1] - 1)];
    const double box = slot_of_[kk] < 0 ? dd[k] : 0.0;
    k_val_[static_cast<std::size_t>(diag_pos_[kk])] = h + box + kPrimalReg;
    true_diag_(pinv_[kk]) = h + box;
  }
  for (int s = 0; s < nk_ - n_; ++s) {
    const int c = slot_constraint_[static_cast<std::size_t>(s)];
    double w_reg, w_true;
    if (is_eq_[static_cast<std::size_t>(c)]) {
      w_reg = kDualReg;
      w_true = 0.0;
    } else if (dd[c] > 1.0 / kFreeRowW) {
      w_reg = w_true = 1.0 / dd[c];
    } else {
      w_reg = w_true = kFreeRowW;
    }
    const auto orig = static_cast<std::size_t>(n_ + s);
    k_val_[static_cast<std::size_t>(diag_pos_[orig])] = -w_reg;
    true_diag_(pinv_[orig]) = -w_true;
  }
  factor_ok_ = NumericFactor();
}

bool SparseQpSolver::NumericFactor() noexcept {
  // ldl_numeric's up-looking LDL' (row k of L from a sparse triangular solve with the rows above),
  // on the pattern recorded at Setup: same operations in the same order, without the elimination
  // tree walk, and with 1/D kept so that each L entry is a product.
  const int* kc = k_col_.data();
  const int* kr = k_row_.data();
  const double* kv = k_val_.data();
  const int* lp = lp_.data();
  const int* li = li_.data();
  double* lx = lx_.data();
  double* d = d_.data();
  double* inv_d = inv_d_.data();
  double* y = y_work_.data();
  const int* ss = sched_start_.data();
  const int* sc = sched_col_.data();
  const int* sp = sched_pos_.data();
  for (int k = 0; k < nk_; ++k) {
    for (int p = kc[k]; p < kc[k + 1]; ++p) y[kr[p]] += kv[p];
    double dk = y[k];
    y[k] = 0.0;
    for (int q = ss[k]; q < ss[k + 1]; ++q) {
      const int i = sc[q];
      const int pos = sp[q];
      const double yi = y[i];
      y[i] = 0.0;
      for (int p = lp[i]; p < pos; ++p) y[li[p]] -= lx[p] * yi;
      const double lki = yi * inv_d[i];
      dk -= lki * yi;
      lx[pos] = lki;
    }
    d[k] = dk;
    if (dk == 0.0) return false;
    inv_d[k] = 1.0 / dk;
  }
  return true;
}

double SparseQpSolver::ReferenceFactorDifference() {
  // The KKT matrix at the last iterate, factored by Factor() and by SuiteSparse's ldl_numeric.
  constexpr double kNoMatch = std::numeric_limits<double>::infinity();
  if (!set_up_) return kNoMatch;
  Factor();
  if (!factor_ok_) return kNoMatch;
  std::vector<int> lnz(lnz_.size()), li(li_.size());
  std::vector<double> lx_ref(lx_.size()), d_ref(d_.size()), y(y_work_.size(), 0.0);
  const int done = ldl_numeric(nk_, k_col_.data(), k_row_.data(), k_val_.data(), lp_.data(),
                               parent_.data(), lnz.data(), li.data(), lx_ref.data(), d_ref.data(),
                               y.data(), pattern_.data(), flag_.data(), nullptr, nullptr);
  if (done != nk_ || li != li_) return kNoMatch;
  double err = 0.0;
  for (std::size_t p = 0; p < lx_.size(); ++p) err = std::max(err, std::abs(lx_[p] - lx_ref[p]) / (1.0 + std::abs(lx_ref[p])));
  for (std::size_t k = 0; k < d_.size(); ++k) err = std::max(err, std::abs(d_[k] - d_ref[k]) / (1.0 + std::abs(d_ref[k])));
  return err;
}

void SparseQpSolver::KktTimes(const Eigen::VectorXd& x, Eigen::VectorXd& out) const noexcept {
  // Permuted space, unregularized diagonal.
  const int* col = k_col_.data();
  const int* row = k_row_.data();
  const double* val = k_val_.data();
  const double* xv = x.data();
  double* o = out.data();
  for (int j = 0; j < nk_; ++j) o[j] = true_diag_(j) * xv[j];
  for (int j = 0; j < nk_; ++j) {
    const double xj = xv[j];
    double acc = 0.0;
    for (int p = col[j]; p < col[j + 1]; ++p) {
      const int i = row[p];
      if (i == j) continue;
      o[i] += val[p] * xj;
      acc += val[p] * xv[i];
    }
    o[j] += acc;
  }
}

void SparseQpSolver::SolveKkt() noexcept {
  // sol_ holds P b on entry and P K^-1 b on return: K_reg^-1 by the factor, then, when refine_,
  // refinement against the unregularized K while the residual is above kRefinementTolerance.
  if (refine_) perm_x_ = sol_;
  ldl_lsolve(nk_, sol_.data(), lp_.data(), li_.data(), lx_.data());
  ldl_dsolve(nk_, sol_.data(), d_.data());
  ldl_ltsolve(nk_, sol_.data(), lp_.data(), li_.data(), lx_.data());
  if (!refine_) return;
  const double scale = 1.0 + perm_x_.lpNorm<Eigen::Infinity>();
  for (int step = 0; step < kRefinementSteps; ++step) {
    KktTimes(sol_, res_);
    res_ = perm_x_ - res_;
    if (res_.lpNorm<Eigen::Infinity>() <= kRefinementTolerance * scale) break;
    ldl_lsolve(nk_, res_.data(), lp_.data(), li_.data(), lx_.data());
    ldl_dsolve(nk_, res_.data(), d_.data());
    ldl_ltsolve(nk_, res_.data(), lp_.data(), li_.data(), lx_.data());
    sol_ += res_;
  }
}

bool SparseQpSolver::Direction(bool corrector, double sigma_mu) noexcept {
  // Per side q of constraint c (sigma = +1 lower, -1 upper) with complementarity target
  // rc = -t lambda (predictor) or -t lambda - dt_aff dlambda_aff + sigma mu (corrector):
  // dt = sigma a_c dz + rp and dlambda = (rc - lambda dt) / t, so that
  // dy_c = sum -sigma dlambda = D_c a_c dz + e_c with e_c = sum -sigma (rc - lambda rp) / t.
  // The right-hand side goes straight into the permuted vector; the step to the boundary is
  // found on the way (amax_).
  const double* t = t_.data();
  const double* lam = lam_.data();
  const double* it = its_.data();
  const double* rp = rps_.data();
  const double* paff = paff_.data();
  const int* sl = side_l_.data();
  const int* su = side_u_.data();
  const int* pinv = pinv_.data();
  double* rc = rcs_.data();
  double* x = sol_.data();
  double* e = e_.data();
  auto side_e = [&](int q, double sig) {
    const double r = corrector ? sigma_mu - t[q] * lam[q] - paff[q] : -t[q] * lam[q];
    rc[q] = r;
    return -sig * (r - lam[q] * rp[q]) * it[q];
  };
  auto constraint_e = [&](int c) {
    double v = 0.0;
    if (sl[c] >= 0) v += side_e(sl[c], 1.0);
    if (su[c] >= 0) v += side_e(su[c], -1.0);
    e[c] = v;
    return v;
  };
  for (int k = 0; k < n_; ++k) {
    const double v = constraint_e(k);
    x[pinv[k]] = -rd_(k) - (slot_of_[static_cast<std::size_t>(k)] < 0 ? v : 0.0);
  }
  for (int s = 0; s < nk_ - n_; ++s) {
    const int c = slot_constraint_[static_cast<std::size_t>(s)];
    const double v = c >= n_ ? constraint_e(c) : e[c];
    double f;
    if (is_eq_[static_cast<std::size_t>(c)]) f = l_eff_(c) - cz_(c);
    else if (dd_(c) > 1.0 / kFreeRowW) f = -v / dd_(c);
    else f = 0.0;
    x[pinv[n_ + s]] = f;
  }
  SolveKkt();
  double* dz = dz_.data();
  double check = 0.0;
  for (int k = 0; k < n_; ++k) {
    dz[k] = x[pinv[k]];
    check += dz[k];
  }
  double* dt = dt_.data();
  double* dl = dlam_.data();
  auto side_step = [&](int q, double sig, double adz) {
    const double d_t = sig * adz + rp[q];
    dt[q] = d_t;
    dl[q] = (rc[q] - lam[q] * d_t) * it[q];
  };
  for (int k = 0; k < n_; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    if (sl[k] >= 0) side_step(sl[k], 1.0, dz[k]);
    if (su[k] >= 0) side_step(su[k], -1.0, dz[k]);
    if (is_eq_[kk]) {
      dy_(k) = x[pinv[n_ + slot_of_[kk]]];
      check += dy_(k);
    }
  }
  for (int j = 0; j < m_; ++j) {
    const int c = n_ + j;
    const auto cc = static_cast<std::size_t>(c);
    double adz = 0.0;
    for (int p = a_start_[static_cast<std::size_t>(j)]; p < a_start_[static_cast<std::size_t>(j) + 1]; ++p)
      adz += a_val_[static_cast<std::size_t>(p)] * dz[a_col_[static_cast<std::size_t>(p)]];
    if (sl[c] >= 0) side_step(sl[c], 1.0, adz);
    if (su[c] >= 0) side_step(su[c], -1.0, adz);
    if (is_eq_[cc]) {
      dy_(c) = x[pinv[n_ + slot_of_[cc]]];
      check += dy_(c);
    }
  }
  // The largest step that keeps every t and lambda >= 0: branch-free ratios (the compiler
  // vectorizes them), four running minima.
  constexpr double kBig = std::numeric_limits<double>::infinity();
  double m0 = kBig, m1 = kBig, m2 = kBig, m3 = kBig;
  int q = 0;
  for (; q + 1 < ns_; q += 2) {
    const double r0 = dt[q] < 0.0 ? -t[q] / dt[q] : kBig;
    const double r1 = dl[q] < 0.0 ? -lam[q] / dl[q] : kBig;
    const double r2 = dt[q + 1] < 0.0 ? -t[q + 1] / dt[q + 1] : kBig;
    const double r3 = dl[q + 1] < 0.0 ? -lam[q + 1] / dl[q + 1] : kBig;
    m0 = r0 < m0 ? r0 : m0;
    m1 = r1 < m1 ? r1 : m1;
    m2 = r2 < m2 ? r2 : m2;
    m3 = r3 < m3 ? r3 : m3;
  }
  for (; q < ns_; ++q) {
    if (dt[q] < 0.0) m0 = std::min(m0, -t[q] / dt[q]);
    if (dl[q] < 0.0) m1 = std::min(m1, -lam[q] / dl[q]);
  }
  amax_ = std::min(std::min(m0, m1), std::min(m2, m3));
  return std::isfinite(check);
}

double SparseQpSolver::StepToBoundary(double fraction) const noexcept {
  return std::min(1.0, fraction * amax_);
}

bool SparseQpSolver::Infeasible() noexcept {
  // Farkas: y = lambda_u - lambda_l (and the equalities' y) with C'y ~ 0 and u'lambda_u -
  // l'lambda_l < 0 proves that no z satisfies the constraints.
  const double big = ymult_.lpNorm<Eigen::Infinity>();
  if (!(big >= 1e8)) return false;
  double support = 0.0;
  for (int q = 0; q < neq_; ++q) {
    const int c = eq_c_[static_cast<std::size_t>(q)];
    support += ymult_(c) * l_eff_(c);
  }
  for (int s = 0; s < ns_; ++s) support -= side_sig_(s) * lam_(s) * side_b_(s);
  Eigen::VectorXd& cty = tmp_n_;
  cty.setZero();
  AddCTranspose(ymult_, cty);
  return cty.lpNorm<Eigen::Infinity>() <= 1e-6 * big && support < -1e-6 * big;
}

void SparseQpSolver::ShiftWarmStart(int stage_vars, int stage_rows) noexcept {
  warm_requested_ = set_up_ && have_prev_ && stage_vars >= 0 && stage_vars <= n_ && stage_rows >= 0 &&
                    stage_rows <= m_;
  warm_stage_vars_ = stage_vars;
  warm_stage_rows_ = stage_rows;
}

namespace {
// The source of entry k after a shift by one stage of `stage` entries: the next stage's entry;
// the last whole stage keeps its own; entries past the whole stages (a slack) keep theirs.
int ShiftSource(int k, int count, int stage) noexcept {
  if (stage <= 0) return k;
  const int staged = count / stage * stage;
  return k + stage < staged ? k + stage : k;
}
}  // namespace

void SparseQpSolver::InitialPoint(bool warm) noexcept {
  y_.setZero();
  if (warm) {
    // The previous solution shifted by one stage; slacks from the new constraint values and
    // multipliers from the previous ones, kept off zero (an interior point started on the
    // boundary stalls): t >= kWarmFloor, lambda >= kWarmMu / t.
    for (int k = 0; k < n_; ++k) z_(k) = prev_z_(ShiftSource(k, n_, warm_stage_vars_));
    ConstraintValues(z_, cz_);
    for (int c = 0; c < nc_; ++c) {
      const int src = c < n_ ? ShiftSource(c, n_, warm_stage_vars_)
                             : n_ + ShiftSource(c - n_, m_, warm_stage_rows_);
      const auto k = static_cast<std::size_t>(c);
      if (is_eq_[k]) y_(c) = prev_y_(src);
      if (side_l_[k] >= 0) {
        const int s = side_l_[k];
        t_(s) = std::max(cz_(c) - l_eff_(c), kWarmFloor);
        lam_(s) = std::max(prev_ll_(src), kWarmMu / t_(s));
      }
      if (side_u_[k] >= 0) {
        const int s = side_u_[k];
        t_(s) = std::max(u_eff_(c) - cz_(c), kWarmFloor);
        lam_(s) = std::max(prev_lu_(src), kWarmMu / t_(s));
      }
    }
    return;
  }
  // Cold: z = 0 moved into the box, unit slacks at least, unit multipliers.
  for (int k = 0; k < n_; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    double v = 0.0;
    if (has_l_[kk] && has_u_[kk]) {
      if (v <= l_eff_(k) || v >= u_eff_(k)) v = 0.5 * (l_eff_(k) + u_eff_(k));
    } else if (has_l_[kk] && v <= l_eff_(k)) {
      v = l_eff_(k) + 1.0;
    } else if (has_u_[kk] && v >= u_eff_(k)) {
      v = u_eff_(k) - 1.0;
    }
    z_(k) = v;
  }
  ConstraintValues(z_, cz_);
  for (int s = 0; s < ns_; ++s) {
    t_(s) = std::max(side_sig_(s) * (cz_(side_c_[static_cast<std::size_t>(s)]) - side_b_(s)), 1.0);
    lam_(s) = 1.0;
  }
}

QpResult SparseQpSolver::Solve() noexcept {
  QpResult result;
  if (!set_up_) {
    result.status = QpStatus::kNotSetUp;
    return result;
  }
  // Sides of each constraint for this solve.
  bool bad = !g_.allFinite();
  bool infeasible = false;
  ns_ = neq_ = 0;
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    double l = lo_(c), u = hi_(c);
    if (std::isnan(l) || std::isnan(u)) bad = true;
    if (l > u) infeasible = true;
    is_eq_[k] = 0;
    if (l == u && std::isfinite(l)) {
      if (slot_of_[k] >= 0) {
        is_eq_[k] = 1;
        eq_c_[static_cast<std::size_t>(neq_++)] = c;
      } else {  // fixed after Setup without a slot: a thin interval inside the tolerance
        l -= 0.25 * settings_.primal_tolerance;
        u += 0.25 * settings_.primal_tolerance;
      }
    }
    l_eff_(c) = l;
    u_eff_(c) = u;
    has_l_[k] = !is_eq_[k] && l > -kInf;
    has_u_[k] = !is_eq_[k] && u < kInf;
    side_l_[k] = side_u_[k] = -1;
    if (has_l_[k]) {
      side_l_[k] = ns_;
      side_c_[static_cast<std::size_t>(ns_)] = c;
      side_sig_(ns_) = 1.0;
      side_b_(ns_++) = l;
    }
    if (has_u_[k]) {
      side_u_[k] = ns_;
      side_c_[static_cast<std::size_t>(ns_)] = c;
      side_sig_(ns_) = -1.0;
      side_b_(ns_++) = u;
    }
  }
  y_.setZero();
  if (bad || infeasible) {
    warm_requested_ = false;
    z_.setZero();
    t_.setZero();
    lam_.setZero();
    Finish(bad ? QpStatus::kNumericalError : QpStatus::kInfeasible, 0, &result);
    return result;
  }
  // Without refinement first (the MPC's KKT systems never need it); a numerical breakdown
  // repeats the solve with refinement from the same start.
  // A warm start that has not converged within kWarmIterationBudget restarts cold (a shifted
  // iterate can sit in a corner that the path-following steps leave only slowly).
  const bool warm = warm_requested_;
  warm_requested_ = false;
  const int cap = settings_.max_iterations > 0 ? settings_.max_iterations : kDefaultIterationCap;
  int iterations = 0;
  refine_ = false;
  QpStatus status = Iterate(warm, warm ? std::min(cap, kWarmIterationBudget) : cap, &iterations);
  if (warm && status == QpStatus::kMaxIterations && iterations < cap) {
    int more = 0;
    status = Iterate(false, cap - iterations, &more);
    iterations += more;
  }
  if (status == QpStatus::kNumericalError) {
    int more = 0;
    refine_ = true;
    status = Iterate(false, cap, &more);
    iterations += more;
  }
  Finish(status, iterations, &result);
  return result;
}

QpStatus SparseQpSolver::Iterate(bool warm, int cap, int* iterations) noexcept {
  InitialPoint(warm);
  const int pairs = ns_;
  const double primal_tol = 0.1 * settings_.primal_tolerance;
  const double dual_tol = kDualTolerance * (1.0 + g_.lpNorm<Eigen::Infinity>());
  QpStatus status = QpStatus::kMaxIterations;
  const int* sl = side_l_.data();
  const int* su = side_u_.data();
  const double* sb = side_b_.data();
  double* t = t_.data();
  double* lam = lam_.data();
  double* rps = rps_.data();
  double* paff = paff_.data();
  int it = 0;
  for (;; ++it) {
    // Residuals at the current iterate.
    ConstraintValues(z_, cz_);
    const double* cz = cz_.data();
    double* ym = ymult_.data();
    double rp = 0.0, comp = 0.0, mu = 0.0;
    for (int c = 0; c < nc_; ++c) {
      double y = 0.0;
      if (is_eq_[static_cast<std::size_t>(c)]) {
        y = y_(c);
        rp = std::max(rp, std::abs(cz[c] - l_eff_(c)));
      }
      if (const int q = sl[c]; q >= 0) {
        const double r = cz[c] - sb[q] - t[q];
        rps[q] = r;
        rp = std::max(rp, std::abs(r));
        const double p = t[q] * lam[q];
        comp = std::max(comp, p);
        mu += p;
        y -= lam[q];
      }
      if (const int q = su[c]; q >= 0) {
        const double r = sb[q] - cz[c] - t[q];
        rps[q] = r;
        rp = std::max(rp, std::abs(r));
        const double p = t[q] * lam[q];
        comp = std::max(comp, p);
        mu += p;
        y += lam[q];
      }
      ym[c] = y;
    }
    mu = pairs > 0 ? mu / pairs : 0.0;
    HTimes(z_, rd_);
    rd_ += g_;
    AddCTranspose(ymult_, rd_);
    const double rdual = rd_.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(rdual) || !std::isfinite(rp) || !std::isfinite(mu)) {
      status = QpStatus::kNumericalError;
      break;
    }
    if (rp <= primal_tol && rdual <= dual_tol && comp <= kComplementarityTolerance) {
      status = QpStatus::kSolved;
      break;
    }
    if (Infeasible()) {
      status = QpStatus::kInfeasible;
      break;
    }
    if (it >= cap) break;

    Factor();
    if (!factor_ok_) {
      status = QpStatus::kNumericalError;
      break;
    }
    // Predictor (affine scaling).
    if (!Direction(false, 0.0)) {
      status = QpStatus::kNumericalError;
      break;
    }
    const double* dt = dt_.data();
    const double* dl = dlam_.data();
    if (pairs > 0) {
      const double a = StepToBoundary(1.0);
      double mu_aff = 0.0;
      for (int q = 0; q < ns_; ++q) {
        mu_aff += (t[q] + a * dt[q]) * (lam[q] + a * dl[q]);
        paff[q] = dt[q] * dl[q];
      }
      mu_aff /= pairs;
      double sigma = std::clamp(mu_aff / mu, 0.0, 1.0);
      sigma = sigma * sigma * sigma;
      // Corrector: centring plus the second-order term of the predictor.
      if (!Direction(true, sigma * mu)) {
        status = QpStatus::kNumericalError;
        break;
      }
    }
    const double alpha = pairs > 0 ? StepToBoundary(kFractionToBoundary) : 1.0;
    z_ += alpha * dz_;
    for (int q = 0; q < ns_; ++q) {
      t[q] += alpha * dt[q];
      lam[q] += alpha * dl[q];
    }
    for (int q = 0; q < neq_; ++q) {
      const int c = eq_c_[static_cast<std::size_t>(q)];
      y_(c) += alpha * dy_(c);
    }
  }
  *iterations = it;
  return status;
}

void SparseQpSolver::Finish(QpStatus status, int iterations, QpResult* result) noexcept {
  // Per-constraint slacks and multipliers (for the active set and the next warm start).
  tl_.setZero();
  tu_.setZero();
  ll_.setZero();
  lu_.setZero();
  for (int s = 0; s < ns_; ++s) {
    const int c = side_c_[static_cast<std::size_t>(s)];
    if (side_sig_(s) > 0) {
      tl_(c) = t_(s);
      ll_(c) = lam_(s);
    } else {
      tu_(c) = t_(s);
      lu_(c) = lam_(s);
    }
  }
  for (int k = 0; k < n_; ++k) {
    double v = std::isfinite(z_(k)) && status != QpStatus::kNumericalError ? z_(k) : 0.0;
    v = std::min(std::max(v, lo_(k)), hi_(k));  // lb <= ub unless infeasible
    if (!std::isfinite(v)) v = 0.0;
    solution_(k) = v;
  }
  int active = 0;
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    double y;
    ActiveSide side = ActiveSide::kInactive;
    if (is_eq_[k]) {
      y = y_(c);
      side = y >= 0.0 ? ActiveSide::kUpper : ActiveSide::kLower;
    } else {
      y = lu_(c) - ll_(c);
      if (has_u_[k] && lu_(c) > tu_(c)) side = ActiveSide::kUpper;
      else if (has_l_[k] && ll_(c) > tl_(c)) side = ActiveSide::kLower;
    }
    if (status == QpStatus::kNumericalError || !std::isfinite(y)) y = 0.0;
    multipliers_(c) = y;
    active_set_[k] = side;
    active += side != ActiveSide::kInactive ? 1 : 0;
  }
  // The warm start of a later ShiftWarmStart(): this iterate when it is a usable one.
  have_prev_ = (status == QpStatus::kSolved || status == QpStatus::kMaxIterations) && z_.allFinite() &&
               y_.allFinite() && t_.head(ns_).allFinite() && lam_.head(ns_).allFinite();
  if (have_prev_) {
    prev_z_ = z_;
    prev_y_ = y_;
    prev_tl_ = tl_;
    prev_tu_ = tu_;
    prev_ll_ = ll_;
    prev_lu_ = lu_;
  }
  result->status = status;
  result->iterations = iterations;
  result->active_constraints = active;
  // Objective and violation of the returned solution.
  HTimes(solution_, tmp_n_);
  result->objective = 0.5 * solution_.dot(tmp_n_) + g_.dot(solution_);
  ConstraintValues(solution_, cz_);
  double viol = 0.0;
  for (int c = 0; c < nc_; ++c) viol = std::max({viol, lo_(c) - cz_(c), cz_(c) - hi_(c)});
  result->max_violation = viol;
}

}  // namespace rigmpc
