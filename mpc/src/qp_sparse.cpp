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
// The step goes this fraction of the way to the boundary, or 1 - mu when that is closer to 1: far
// from the solution the iterates keep off the boundary, near it (mu -> 0) the step tends to the
// full Newton step, so that the residuals fall by more than 1 / (1 - 0.995) per iteration.
// Below kLongStepMuFloor the step stays at the fraction: with mu ~ 1e-11 a step of 1 - mu puts
// slacks 1e-20 from the boundary, the KKT matrix's diagonal spans 40 orders of magnitude and the
// next directions carry its rounding (random test QP 13 without FMA contraction: the dual residual
// rose from 4e-10 to 1e-6 and the factorization broke down).
constexpr double kFractionToBoundary = 0.995;
constexpr double kLongStepMuFloor = 1e-9;
constexpr int kRefinementSteps = 3;
constexpr double kRefinementTolerance = 1e-9;
// Warm start: slacks at least kWarmFloor, multipliers at least kWarmMu / slack (the shifted
// iterate near the central path at mu ~ kWarmMu instead of on the boundary). Tuned on the
// closed-loop sequence of `rigmpc bench` at N = 1000: 2 iterations median (71 % of the ticks
// take at most 2, p90 7, p99 12; with 1e-2 / 1e-4: 3 median, p90 5, p99 8), 12 cold.
constexpr double kWarmFloor = 1e-5;
constexpr double kWarmMu = 1e-6;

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

// The elimination order `perm` (new -> old) with its chain eliminated from both ends: the
// independent rows that `perm` starts with (no children in the elimination tree `parent`) first,
// then the rest alternately from its start and from its end, meeting in the middle.
std::vector<int> TwoEndedOrder(const std::vector<int>& perm, const std::vector<int>& parent) {
  const std::size_t nk = perm.size();
  std::vector<char> has_child(nk, 0);
  for (std::size_t k = 0; k < nk; ++k)
    if (parent[k] >= 0) has_child[static_cast<std::size_t>(parent[k])] = 1;
  std::size_t lead = 0;
  while (lead < nk && !has_child[lead]) ++lead;
  std::vector<int> order(perm.begin(), perm.begin() + static_cast<std::ptrdiff_t>(lead));
  std::size_t lo = lead, hi = nk;
  while (lo < hi) {
    order.push_back(perm[lo++]);
    if (lo < hi) order.push_back(perm[--hi]);
  }
  return order;
}

// 1/t and 1/lambda of one side of every inequality entry from one division, 1/(t lambda); a
// masked side (mask 0: t = 1, lambda = 0) counts lambda as 1.
void SideInverses(int n, const double* __restrict t, const double* __restrict lambda, const double* __restrict mask,
                  double* __restrict inv_t, double* __restrict inv_lambda) noexcept {
  for (int i = 0; i < n; ++i) {
    const double l = lambda[i] + (1.0 - mask[i]);
    const double w = 1.0 / (t[i] * l);
    inv_t[i] = l * w;
    inv_lambda[i] = t[i] * w;
  }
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

SparseQpSolver::UpperTriangle SparseQpSolver::StoreHessian(const Eigen::SparseMatrix<double>& hessian) {
  // H's upper triangle by columns, every diagonal entry present (last in its column).
  const auto n = static_cast<std::size_t>(n_);
  UpperTriangle upper;
  std::vector<int>& h_col = upper.col;
  std::vector<int>& h_row = upper.row;
  std::vector<double>& h_val = upper.val;
  h_col.assign(n + 1, 0);
  {
    Eigen::SparseMatrix<double> H = hessian;
    H.makeCompressed();
    for (int j = 0; j < n_; ++j) {
      double diag = 0.0;
      for (Eigen::SparseMatrix<double>::InnerIterator it(H, j); it; ++it) {
        const int i = static_cast<int>(it.row());
        if (i < j) {
          h_row.push_back(i);
          h_val.push_back(it.value());
        } else if (i == j) {
          diag += it.value();
        }
      }
      h_row.push_back(j);
      h_val.push_back(diag);
      h_col[static_cast<std::size_t>(j) + 1] = static_cast<int>(h_row.size());
    }
  }
  // The same H with both triangles, by rows (for the products), and its diagonal.
  {
    std::vector<std::vector<std::pair<int, double>>> rows(n);
    h_diag_.assign(n, 0.0);
    for (int j = 0; j < n_; ++j)
      for (int p = h_col[static_cast<std::size_t>(j)]; p < h_col[static_cast<std::size_t>(j) + 1]; ++p) {
        const int i = h_row[static_cast<std::size_t>(p)];
        const double v = h_val[static_cast<std::size_t>(p)];
        if (i == j) {
          h_diag_[static_cast<std::size_t>(j)] = v;
          if (v != 0.0) rows[static_cast<std::size_t>(j)].emplace_back(j, v);
        } else if (v != 0.0) {
          rows[static_cast<std::size_t>(i)].emplace_back(j, v);
          rows[static_cast<std::size_t>(j)].emplace_back(i, v);
        }
      }
    hs_start_.assign(n + 1, 0);
    hs_col_.clear();
    hs_val_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      std::sort(rows[i].begin(), rows[i].end());
      for (const auto& [col, v] : rows[i]) {
        hs_col_.push_back(col);
        hs_val_.push_back(v);
      }
      hs_start_[i + 1] = static_cast<int>(hs_col_.size());
    }
  }
  return upper;
}

void SparseQpSolver::StoreConstraints(const Eigen::SparseMatrix<double>& constraints) {
  const auto n = static_cast<std::size_t>(n_);
  // A by rows and by columns.
  a_start_.assign(static_cast<std::size_t>(m_) + 1, 0);
  a_col_.clear();
  a_val_.clear();
  at_start_.assign(n + 1, 0);
  at_row_.clear();
  at_val_.clear();
  if (m_ > 0) {
    Eigen::SparseMatrix<double, Eigen::RowMajor> A = constraints;
    A.makeCompressed();
    for (int j = 0; j < m_; ++j) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, j); it; ++it) {
        if (it.value() == 0.0) continue;
        a_col_.push_back(static_cast<int>(it.col()));
        a_val_.push_back(it.value());
      }
      a_start_[static_cast<std::size_t>(j) + 1] = static_cast<int>(a_col_.size());
    }
    Eigen::SparseMatrix<double, Eigen::ColMajor> Ac = constraints;
    Ac.makeCompressed();
    for (int k = 0; k < n_; ++k) {
      for (Eigen::SparseMatrix<double, Eigen::ColMajor>::InnerIterator it(Ac, k); it; ++it) {
        if (it.value() == 0.0) continue;
        at_row_.push_back(static_cast<int>(it.row()));
        at_val_.push_back(it.value());
      }
      at_start_[static_cast<std::size_t>(k) + 1] = static_cast<int>(at_row_.size());
    }
  }
}

void SparseQpSolver::AssignSlots() {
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
}

std::vector<SparseQpSolver::KktEntry> SparseQpSolver::KktPattern(const UpperTriangle& upper) const {
  // The KKT pattern (upper triangle, original ordering) as entries (row, col, fixed value).
  std::vector<KktEntry> entries;
  entries.reserve(upper.val.size() + a_val_.size() + static_cast<std::size_t>(nk_));
  for (int j = 0; j < n_; ++j)
    for (int p = upper.col[static_cast<std::size_t>(j)]; p < upper.col[static_cast<std::size_t>(j) + 1]; ++p)
      entries.push_back({upper.row[static_cast<std::size_t>(p)], j, upper.val[static_cast<std::size_t>(p)]});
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
  return entries;
}

// AMD on the original pattern.
void SparseQpSolver::OrderAmd(const std::vector<KktEntry>& entries) {
  std::vector<int> ap(static_cast<std::size_t>(nk_) + 1, 0), ai;
  std::vector<KktEntry> by_col = entries;
  std::stable_sort(by_col.begin(), by_col.end(), [](const KktEntry& a, const KktEntry& b) {
    return std::tie(a.col, a.row) < std::tie(b.col, b.row);
  });
  ai.reserve(by_col.size());
  for (const KktEntry& e : by_col) {
    ai.push_back(e.row);
    ++ap[static_cast<std::size_t>(e.col) + 1];
  }
  for (int j = 0; j < nk_; ++j) ap[static_cast<std::size_t>(j) + 1] += ap[static_cast<std::size_t>(j)];
  perm_.assign(static_cast<std::size_t>(nk_), 0);
  const int status = amd_order(nk_, ap.data(), ai.data(), perm_.data(), nullptr, nullptr);
  if (status != AMD_OK && status != AMD_OK_BUT_JUMBLED)
    throw std::runtime_error("SparseQpSolver: AMD ordering failed (" + std::to_string(status) + ")");
}

// Permutes the pattern by `perm` (new -> old) into k_col_/k_row_/k_val_ and runs ldl_symbolic: the
// factor's size, and the height of the elimination tree (the longest chain of rows that depend on
// each other: the critical path of the factorization and of the triangular solves).
int SparseQpSolver::Analyse(const std::vector<KktEntry>& entries, const std::vector<int>& perm, int* height) {
  const auto nk = static_cast<std::size_t>(nk_);
  pinv_.assign(nk, 0);
  for (int k = 0; k < nk_; ++k) pinv_[static_cast<std::size_t>(perm[static_cast<std::size_t>(k)])] = k;
  std::vector<KktEntry> permuted;
  permuted.reserve(entries.size());
  for (const KktEntry& e : entries) {
    const int pi = pinv_[static_cast<std::size_t>(e.row)], pj = pinv_[static_cast<std::size_t>(e.col)];
    permuted.push_back({std::min(pi, pj), std::max(pi, pj), e.value});
  }
  std::sort(permuted.begin(), permuted.end(), [](const KktEntry& a, const KktEntry& b) {
    return std::tie(a.col, a.row) < std::tie(b.col, b.row);
  });
  k_col_.assign(nk + 1, 0);
  k_row_.clear();
  k_val_.clear();
  diag_pos_.assign(nk, -1);
  for (const KktEntry& e : permuted) {
    if (e.row == e.col) diag_pos_[static_cast<std::size_t>(perm[static_cast<std::size_t>(e.col)])] =
        static_cast<int>(k_row_.size());
    k_row_.push_back(e.row);
    k_val_.push_back(e.value);
    ++k_col_[static_cast<std::size_t>(e.col) + 1];
  }
  for (int j = 0; j < nk_; ++j) k_col_[static_cast<std::size_t>(j) + 1] += k_col_[static_cast<std::size_t>(j)];
  lp_.assign(nk + 1, 0);
  parent_.assign(nk, 0);
  lnz_.assign(nk, 0);
  flag_.assign(nk, 0);
  ldl_symbolic(nk_, k_col_.data(), k_row_.data(), lp_.data(), parent_.data(), lnz_.data(),
               flag_.data(), nullptr, nullptr);
  std::vector<int> level(nk, 1);
  *height = nk_ > 0 ? 1 : 0;
  for (int k = 0; k < nk_; ++k) {
    const int p = parent_[static_cast<std::size_t>(k)];
    if (p >= 0) level[static_cast<std::size_t>(p)] = std::max(level[static_cast<std::size_t>(p)], level[static_cast<std::size_t>(k)] + 1);
    *height = std::max(*height, level[static_cast<std::size_t>(k)]);
  }
  return lp_[nk];
}

void SparseQpSolver::ChooseOrdering(const std::vector<KktEntry>& entries) {
  OrderAmd(entries);
  int height = 0;
  const int amd_nnz = Analyse(entries, perm_, &height);
  {
    // A banded matrix (the MPC's) gives AMD one long chain from one end of the horizon to the
    // other: each row of the factorization and of the solves waits for the one before. The same
    // chain eliminated from both ends at once, interleaved, has the same fill but half the
    // height, and the processor overlaps the two halves. Kept only when it is that.
    std::vector<int> two_ended = TwoEndedOrder(perm_, parent_);
    int two_height = 0;
    const int two_nnz = Analyse(entries, two_ended, &two_height);
    if (two_nnz <= amd_nnz + amd_nnz / 20 && 4 * two_height <= 3 * height) {
      perm_ = std::move(two_ended);
    } else {
      Analyse(entries, perm_, &height);
    }
  }
}

void SparseQpSolver::AllocateFactor() {
  const auto nk = static_cast<std::size_t>(nk_);
  diag_reg_.assign(nk, 0.0);
  pattern_.assign(nk, 0);
  li_.assign(static_cast<std::size_t>(std::max(lp_[nk], 1)), 0);
  lx_.assign(static_cast<std::size_t>(std::max(lp_[nk], 1)), 0.0);
  l_row_.assign(static_cast<std::size_t>(std::max(lp_[nk], 1)), 0.0);
  d_.assign(nk, 0.0);
  inv_d_.assign(nk, 0.0);
  y_work_.assign(nk, 0.0);
  ref_lnz_.assign(nk, 0);
  ref_li_.assign(li_.size(), 0);
  ref_lx_.assign(lx_.size(), 0.0);
  ref_d_.assign(nk, 0.0);
  ref_y_.assign(nk, 0.0);
}

void SparseQpSolver::RecordFactorSchedule() {
  const auto nk = static_cast<std::size_t>(nk_);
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
}

void SparseQpSolver::AllocateIterates() {
  const auto nc = static_cast<std::size_t>(nc_);
  has_l_.assign(nc, 0);
  has_u_.assign(nc, 0);
  is_eq_.assign(nc, 0);
  ic_.assign(nc, 0);
  ikp_.assign(nc, 0);
  idiag_.assign(nc, 0);
  eqc_.assign(nc, 0);
  eqkp_.assign(nc, 0);
  ni_ = nib_ = pairs_ = neq_ = 0;
  kind_.assign(nc, 0);
  lists_valid_ = false;
  for (Eigen::VectorXd* v : {&bound_hdiag_, &bound_lo_, &bound_up_, &mask_lo_, &mask_up_, &slack_lo_, &slack_up_,
                             &mult_lo_, &mult_up_, &inv_slack_lo_, &inv_slack_up_, &inv_mult_lo_, &inv_mult_up_,
                             &step_slack_lo_, &step_slack_up_, &step_mult_lo_, &step_mult_up_, &rpl_, &rpu_, &rcl_,
                             &rcu_, &id_, &ie_, &iadz_, &istep_, &eqv_, &yeq_, &dyeq_, &l_eff_, &u_eff_, &cz_,
                             &ymult_, &c_tl_, &c_tu_, &c_ll_, &c_lu_, &prev_y_, &prev_ll_, &prev_lu_}) {
    v->setZero(nc_);
  }
  for (Eigen::VectorXd* v : {&z_, &rd_, &dz_, &tmp_n_, &prev_z_}) v->setZero(n_);
  for (Eigen::VectorXd* v : {&sol_, &res_, &perm_x_, &true_diag_}) v->setZero(nk_);
  have_prev_ = false;
  warm_requested_ = false;
}

void SparseQpSolver::Setup(const SparseQpData& qp) {
  ValidateSparseQpData(qp);
  set_up_ = false;
  n_ = static_cast<int>(qp.H.rows());
  m_ = static_cast<int>(qp.A.rows());
  nc_ = n_ + m_;
  const UpperTriangle upper = StoreHessian(qp.H);
  StoreConstraints(qp.A);
  g_ = qp.g;
  lo_.resize(nc_);
  hi_.resize(nc_);
  lo_ << qp.lb, qp.lbA;
  hi_ << qp.ub, qp.ubA;
  AssignSlots();
  const std::vector<KktEntry> entries = KktPattern(upper);
  ChooseOrdering(entries);
  AllocateFactor();
  RecordFactorSchedule();
  AllocateIterates();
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

double SparseQpSolver::RowTimes(int row, const double* z) const noexcept {
  const int* col = a_col_.data();
  const double* val = a_val_.data();
  double s = 0.0;
  for (int p = a_start_[static_cast<std::size_t>(row)]; p < a_start_[static_cast<std::size_t>(row) + 1]; ++p)
    s += val[p] * z[col[p]];
  return s;
}

void SparseQpSolver::ConstraintValues(const Eigen::VectorXd& z, Eigen::VectorXd& out) const noexcept {
  out.head(n_) = z;
  for (int j = 0; j < m_; ++j) out(n_ + j) = RowTimes(j, z.data());
}

void SparseQpSolver::Gradient(const Eigen::VectorXd& z, const Eigen::VectorXd& y, bool with_h_g,
                              Eigen::VectorXd& out) const noexcept {
  // Row k: (H z)_k + g_k + y_k + (A'y)_k, all as gathers (H by rows, A by columns).
  const int* hs = hs_start_.data();
  const int* hc = hs_col_.data();
  const double* hv = hs_val_.data();
  const int* as = at_start_.data();
  const int* ar = at_row_.data();
  const double* av = at_val_.data();
  const double* zv = z.data();
  const double* yv = y.data();
  const double* yr = yv + n_;
  const double* g = g_.data();
  double* o = out.data();
  for (int k = 0; k < n_; ++k) {
    double s = yv[k];
    if (with_h_g) {
      s += g[k];
      for (int p = hs[k]; p < hs[k + 1]; ++p) s += hv[p] * zv[hc[p]];
    }
    for (int p = as[k]; p < as[k + 1]; ++p) s += av[p] * yr[ar[p]];
    o[k] = s;
  }
}

void SparseQpSolver::HTimes(const Eigen::VectorXd& z, Eigen::VectorXd& out) const noexcept {
  const int* hs = hs_start_.data();
  const int* hc = hs_col_.data();
  const double* hv = hs_val_.data();
  for (int k = 0; k < n_; ++k) {
    double s = 0.0;
    for (int p = hs[k]; p < hs[k + 1]; ++p) s += hv[p] * z(hc[p]);
    out(k) = s;
  }
}

void SparseQpSolver::Factor() noexcept {
  // Per inequality entry: D = sum lambda / t; then the diagonal: D on the variable's (bounds) or
  // -1/D on the slot's (rows). The other diagonal entries were set for this Solve() by
  // BuildLists. Also 1/t and 1/lambda (used by both directions of the iteration), from one
  // division per side: 1/(t lambda) (a masked side, t = 1 and lambda = 0, counts lambda as 1).
  SideInverses(ni_, slack_lo_.data(), mult_lo_.data(), mask_lo_.data(), inv_slack_lo_.data(), inv_mult_lo_.data());
  SideInverses(ni_, slack_up_.data(), mult_up_.data(), mask_up_.data(), inv_slack_up_.data(), inv_mult_up_.data());
  const double* __restrict ll = mult_lo_.data();
  const double* __restrict lu = mult_up_.data();
  const double* __restrict itl = inv_slack_lo_.data();
  const double* __restrict itu = inv_slack_up_.data();
  double* __restrict dd = id_.data();
  for (int i = 0; i < ni_; ++i) dd[i] = ll[i] * itl[i] + lu[i] * itu[i];
  double* __restrict kv = k_val_.data();
  const int* __restrict diag = idiag_.data();
  const double* __restrict hd = bound_hdiag_.data();
  for (int i = 0; i < nib_; ++i) kv[diag[i]] = hd[i] + dd[i];
  for (int i = nib_; i < ni_; ++i) kv[diag[i]] = dd[i] > 1.0 / kFreeRowW ? -1.0 / dd[i] : -kFreeRowW;
  factor_ok_ = NumericFactor();
}

bool SparseQpSolver::NumericFactor() noexcept {
  // A copy of SuiteSparse LDL's ldl_numeric, kept because it is twice as fast: its up-looking LDL'
  // (row k of L from a sparse triangular solve with the rows above) on the pattern recorded at
  // Setup, the same operations in the same order, without the elimination tree walk, and with 1/D
  // kept so that each L entry is a product (bench/sparse_factor_bench.cpp: 55 us against 112 us at
  // N = 1000; the test ReplayedFactorizationEqualsLdlNumeric holds the two factors to 1e-12). Row
  // k's entries are also stored in row order (l_row_) for the forward solve.
  const int* kc = k_col_.data();
  const int* kr = k_row_.data();
  const double* kv = k_val_.data();
  const int* lp = lp_.data();
  const int* li = li_.data();
  double* lx = lx_.data();
  double* lr = l_row_.data();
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
      lr[q] = lki;
    }
    d[k] = dk;
    if (dk == 0.0) return false;  // (y is clean: every entry touched was in row k's pattern)
    inv_d[k] = 1.0 / dk;
  }
  return true;
}

bool SparseQpSolver::FactorAtLastIterate(bool with_ldl_numeric) noexcept {
  if (!set_up_) return false;
  if (!with_ldl_numeric) {
    Factor();
    return factor_ok_;
  }
  const int done = ldl_numeric(nk_, k_col_.data(), k_row_.data(), k_val_.data(), lp_.data(), parent_.data(),
                               ref_lnz_.data(), ref_li_.data(), ref_lx_.data(), ref_d_.data(), ref_y_.data(),
                               pattern_.data(), flag_.data(), nullptr, nullptr);
  return done == nk_;
}

double SparseQpSolver::ReferenceFactorDifference() {
  // The KKT matrix at the last iterate, factored by Factor() and by SuiteSparse's ldl_numeric.
  constexpr double kNoMatch = std::numeric_limits<double>::infinity();
  if (!FactorAtLastIterate(false) || !FactorAtLastIterate(true) || ref_li_ != li_) return kNoMatch;
  double err = 0.0;
  for (std::size_t p = 0; p < lx_.size(); ++p)
    err = std::max(err, std::abs(lx_[p] - ref_lx_[p]) / (1.0 + std::abs(ref_lx_[p])));
  for (std::size_t k = 0; k < d_.size(); ++k)
    err = std::max(err, std::abs(d_[k] - ref_d_[k]) / (1.0 + std::abs(ref_d_[k])));
  // The row-ordered copy is the same factor.
  for (std::size_t q = 0; q < l_row_.size() && q < sched_pos_.size(); ++q)
    if (l_row_[q] != lx_[static_cast<std::size_t>(sched_pos_[q])]) return kNoMatch;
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

void SparseQpSolver::SolveWithFactor(double* x) const noexcept {
  // ldl_lsolve, ldl_dsolve and ldl_ltsolve on the factor, fused and in gather form: the forward
  // solve reads L by rows (l_row_), so each x_k is one running sum; the backward solve reads L by
  // columns and applies D^-1 on the way.
  const int* ss = sched_start_.data();
  const int* sc = sched_col_.data();
  const double* lr = l_row_.data();
  for (int k = 0; k < nk_; ++k) {
    double s = x[k];
    for (int q = ss[k]; q < ss[k + 1]; ++q) s -= lr[q] * x[sc[q]];
    x[k] = s;
  }
  const int* lp = lp_.data();
  const int* li = li_.data();
  const double* lx = lx_.data();
  const double* inv_d = inv_d_.data();
  for (int j = nk_ - 1; j >= 0; --j) {
    double s = x[j] * inv_d[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p) s -= lx[p] * x[li[p]];
    x[j] = s;
  }
}

void SparseQpSolver::SolveKkt() noexcept {
  // sol_ holds P b on entry and P K^-1 b on return: K_reg^-1 by the factor, then, when refine_,
  // refinement against the unregularized K while the residual is above kRefinementTolerance.
  if (refine_) perm_x_ = sol_;
  SolveWithFactor(sol_.data());
  if (!refine_) return;
  for (int k = 0; k < nk_; ++k)
    true_diag_(k) = k_val_[static_cast<std::size_t>(diag_pos_[static_cast<std::size_t>(perm_[static_cast<std::size_t>(k)])])] -
                    diag_reg_[static_cast<std::size_t>(k)];
  const double scale = 1.0 + perm_x_.lpNorm<Eigen::Infinity>();
  for (int step = 0; step < kRefinementSteps; ++step) {
    KktTimes(sol_, res_);
    res_ = perm_x_ - res_;
    if (res_.lpNorm<Eigen::Infinity>() <= kRefinementTolerance * scale) break;
    SolveWithFactor(res_.data());
    sol_ += res_;
  }
}

bool SparseQpSolver::BuildLists(bool* infeasible) noexcept {
  // Which sides of each constraint are finite, and whether it is fixed: when that is what the
  // lists were built for (the MPC's ticks change values, not this), only the values are renewed.
  bool bad = false, same = lists_valid_;
  *infeasible = false;
  const double* lo = lo_.data();
  const double* hi = hi_.data();
  for (int c = 0; c < nc_; ++c) {
    const double l = lo[c], u = hi[c];
    bad = bad || std::isnan(l) || std::isnan(u);
    *infeasible = *infeasible || l > u;
    const auto kind = static_cast<unsigned char>((l > -kInf ? 1 : 0) | (u < kInf ? 2 : 0) | (l == u ? 4 : 0));
    same = same && kind == kind_[static_cast<std::size_t>(c)];
    kind_[static_cast<std::size_t>(c)] = kind;
  }
  if (bad || *infeasible) {
    lists_valid_ = false;
    RebuildLists();
    return !bad;
  }
  if (!same) {
    RebuildLists();
    lists_valid_ = true;
    return true;
  }
  for (int i = 0; i < ni_; ++i) {
    const int c = ic_[static_cast<std::size_t>(i)];
    double l = lo[c], u = hi[c];
    if (l == u && c < n_ && slot_of_[static_cast<std::size_t>(c)] < 0) {  // the thin interval
      l -= 0.25 * settings_.primal_tolerance;
      u += 0.25 * settings_.primal_tolerance;
    }
    l_eff_(c) = l;
    u_eff_(c) = u;
    bound_lo_(i) = mask_lo_(i) > 0.0 ? l : 0.0;
    bound_up_(i) = mask_up_(i) > 0.0 ? u : 0.0;
  }
  for (int q = 0; q < neq_; ++q) {
    const int c = eqc_[static_cast<std::size_t>(q)];
    eqv_(q) = l_eff_(c) = u_eff_(c) = lo[c];
  }
  return true;
}

void SparseQpSolver::RebuildLists() noexcept {
  // The bounds without a slot go first (their D is on their variable's diagonal), then every
  // slot: an equality, or an inequality row (a free row too: masked sides, W = kFreeRowW).
  ni_ = nib_ = pairs_ = neq_ = 0;
  ymult_.setZero();
  // The fixed part of the diagonal: H's diagonal + rho for every variable, -delta for the
  // equalities' slots (the inequality entries overwrite theirs at every Factor()).
  for (int k = 0; k < n_; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    k_val_[static_cast<std::size_t>(diag_pos_[kk])] = h_diag_[kk] + kPrimalReg;
    diag_reg_[static_cast<std::size_t>(pinv_[kk])] = kPrimalReg;
  }
  auto add_inequality = [&](int c, double l, double u, int kkt_index) {
    const auto k = static_cast<std::size_t>(c);
    has_l_[k] = l > -kInf;
    has_u_[k] = u < kInf;
    const int i = ni_++;
    ic_[static_cast<std::size_t>(i)] = c;
    ikp_[static_cast<std::size_t>(i)] = pinv_[static_cast<std::size_t>(kkt_index)];
    idiag_[static_cast<std::size_t>(i)] = diag_pos_[static_cast<std::size_t>(kkt_index)];
    bound_hdiag_(i) = c < n_ ? h_diag_[k] + kPrimalReg : 0.0;
    mask_lo_(i) = has_l_[k] ? 1.0 : 0.0;
    mask_up_(i) = has_u_[k] ? 1.0 : 0.0;
    bound_lo_(i) = has_l_[k] ? l : 0.0;
    bound_up_(i) = has_u_[k] ? u : 0.0;
    pairs_ += (has_l_[k] ? 1 : 0) + (has_u_[k] ? 1 : 0);
  };
  for (int c = 0; c < n_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    if (slot_of_[k] >= 0) continue;
    double l = lo_(c), u = hi_(c);
    is_eq_[k] = has_l_[k] = has_u_[k] = 0;
    if (l == u) {  // fixed after Setup without a slot: a thin interval inside the tolerance
      l -= 0.25 * settings_.primal_tolerance;
      u += 0.25 * settings_.primal_tolerance;
    }
    l_eff_(c) = l;
    u_eff_(c) = u;
    if (l > -kInf || u < kInf) add_inequality(c, l, u, c);
  }
  nib_ = ni_;
  for (int s = 0; s < nk_ - n_; ++s) {
    const int c = slot_constraint_[static_cast<std::size_t>(s)];
    const auto k = static_cast<std::size_t>(c);
    const int kkt_index = n_ + s;
    const int pos = pinv_[static_cast<std::size_t>(kkt_index)];
    const double l = lo_(c), u = hi_(c);
    is_eq_[k] = has_l_[k] = has_u_[k] = 0;
    l_eff_(c) = l;
    u_eff_(c) = u;
    diag_reg_[static_cast<std::size_t>(pos)] = 0.0;
    if (l == u && std::isfinite(l)) {
      is_eq_[k] = 1;
      eqc_[static_cast<std::size_t>(neq_)] = c;
      eqkp_[static_cast<std::size_t>(neq_)] = pos;
      eqv_(neq_++) = l;
      k_val_[static_cast<std::size_t>(diag_pos_[static_cast<std::size_t>(kkt_index)])] = -kDualReg;
      diag_reg_[static_cast<std::size_t>(pos)] = -kDualReg;
    } else {
      add_inequality(c, l, u, kkt_index);
    }
  }
}

SparseQpSolver::Residuals SparseQpSolver::ComputeResiduals() noexcept {
  // Primal residuals of the sides (rp = a_c z - l - t_l, u - a_c z - t_u) and of the equalities,
  // complementarity, the multipliers y_c = lambda_u - lambda_l (and the equalities'), and the
  // dual residual H z + g + C'y.
  Residuals r;
  ConstraintValues(z_, cz_);
  const double* cz = cz_.data();
  const int* ic = ic_.data();
  const double* bl = bound_lo_.data();
  const double* bu = bound_up_.data();
  const double* ml = mask_lo_.data();
  const double* mu = mask_up_.data();
  const double* tl = slack_lo_.data();
  const double* tu = slack_up_.data();
  const double* ll = mult_lo_.data();
  const double* lu = mult_up_.data();
  double* rpl = rpl_.data();
  double* rpu = rpu_.data();
  double* ym = ymult_.data();
  double rp = 0.0, comp = 0.0, sum = 0.0, ybig = 0.0;
  for (int i = 0; i < ni_; ++i) {
    const double v = cz[ic[i]];
    const double a = ml[i] * (v - bl[i] - tl[i]);
    const double b = mu[i] * (bu[i] - v - tu[i]);
    rpl[i] = a;
    rpu[i] = b;
    rp = std::max(rp, std::max(std::abs(a), std::abs(b)));
    const double pl = tl[i] * ll[i], pu = tu[i] * lu[i];
    comp = std::max(comp, std::max(pl, pu));
    sum += pl + pu;
    const double y = lu[i] - ll[i];
    ybig = std::max(ybig, std::abs(y));
    ym[ic[i]] = y;
  }
  for (int q = 0; q < neq_; ++q) {
    const int c = eqc_[static_cast<std::size_t>(q)];
    rp = std::max(rp, std::abs(cz[c] - eqv_(q)));
    ym[c] = yeq_(q);
    ybig = std::max(ybig, std::abs(yeq_(q)));
  }
  Gradient(z_, ymult_, true, rd_);
  r.primal = rp;
  r.dual = rd_.lpNorm<Eigen::Infinity>();
  r.complementarity = comp;
  r.mu = pairs_ > 0 ? sum / pairs_ : 0.0;
  r.largest_multiplier = ybig;
  return r;
}

namespace {

// The larger of a and b in the form that maps onto one vector instruction (maxpd).
inline double Larger(double a, double b) noexcept { return a > b ? a : b; }

// Per inequality entry: the complementarity right-hand sides rc of both sides (predictor:
// -t lambda; corrector: sigma_mu - t lambda - dt_aff dlambda_aff, from the predictor's steps) and
// e = sum -sigma (rc - lambda rp) / t. Masked sides give 0 (their t = 1, lambda = 0, step 0).
template <bool kCorrector>
void ComplementarityRhs(int n, double sigma_mu, const double* __restrict ml, const double* __restrict mu,
                        const double* __restrict tl, const double* __restrict tu, const double* __restrict ll,
                        const double* __restrict lu, const double* __restrict dtl, const double* __restrict dtu,
                        const double* __restrict dll, const double* __restrict dlu, const double* __restrict itl,
                        const double* __restrict itu, const double* __restrict rpl, const double* __restrict rpu,
                        double* __restrict rcl, double* __restrict rcu, double* __restrict e) noexcept {
  for (int i = 0; i < n; ++i) {
    double a = -tl[i] * ll[i], b = -tu[i] * lu[i];
    if constexpr (kCorrector) {
      a += ml[i] * sigma_mu - dtl[i] * dll[i];
      b += mu[i] * sigma_mu - dtu[i] * dlu[i];
    }
    rcl[i] = a;
    rcu[i] = b;
    e[i] = (b - lu[i] * rpu[i]) * itu[i] - (a - ll[i] * rpl[i]) * itl[i];
  }
}

// Per inequality entry, from a_c dz: the slacks' steps dt = sigma a_c dz + rp and the
// multipliers' dlambda = (rc - lambda dt) / t, and the largest of -dt / t, -dlambda / lambda
// over both sides (the inverse of the entry's step to the boundary; <= 0 when it has none).
void SideSteps(int n, const double* __restrict ml, const double* __restrict mu, const double* __restrict ll,
               const double* __restrict lu, const double* __restrict itl, const double* __restrict itu,
               const double* __restrict ill, const double* __restrict ilu, const double* __restrict rpl,
               const double* __restrict rpu, const double* __restrict rcl, const double* __restrict rcu,
               const double* __restrict adz, double* __restrict dtl, double* __restrict dtu,
               double* __restrict dll, double* __restrict dlu, double* __restrict inv_step) noexcept {
  for (int i = 0; i < n; ++i) {
    const double a = ml[i] * adz[i] + rpl[i];
    const double b = rpu[i] - mu[i] * adz[i];
    const double la = (rcl[i] - ll[i] * a) * itl[i];
    const double lb = (rcu[i] - lu[i] * b) * itu[i];
    dtl[i] = a;
    dtu[i] = b;
    dll[i] = la;
    dlu[i] = lb;
    inv_step[i] = Larger(Larger(-a * itl[i], -b * itu[i]), Larger(-la * ill[i], -lb * ilu[i]));
  }
}

}  // namespace

bool SparseQpSolver::Direction(bool corrector, double sigma_mu) noexcept {
  // Per inequality entry with sides l (sigma = +1) and u (sigma = -1), complementarity target
  // rc = -t lambda (predictor) or sigma_mu - t lambda - dt_aff dlambda_aff (corrector):
  // dt = sigma a_c dz + rp and dlambda = (rc - lambda dt) / t, so that
  // dy_c = sum -sigma dlambda = D_c a_c dz + e_c with e_c = sum -sigma (rc - lambda rp) / t.
  // The corrector reads the predictor's dt, dlambda before overwriting them.
  if (corrector) {
    ComplementarityRhs<true>(ni_, sigma_mu, mask_lo_.data(), mask_up_.data(), slack_lo_.data(), slack_up_.data(),
                             mult_lo_.data(), mult_up_.data(), step_slack_lo_.data(), step_slack_up_.data(),
                             step_mult_lo_.data(), step_mult_up_.data(), inv_slack_lo_.data(), inv_slack_up_.data(),
                             rpl_.data(), rpu_.data(), rcl_.data(), rcu_.data(), ie_.data());
  } else {
    ComplementarityRhs<false>(ni_, 0.0, mask_lo_.data(), mask_up_.data(), slack_lo_.data(), slack_up_.data(),
                              mult_lo_.data(), mult_up_.data(), step_slack_lo_.data(), step_slack_up_.data(),
                              step_mult_lo_.data(), step_mult_up_.data(), inv_slack_lo_.data(), inv_slack_up_.data(),
                              rpl_.data(), rpu_.data(), rcl_.data(), rcu_.data(), ie_.data());
  }
  // The right-hand side, straight into the permuted vector.
  double* __restrict x = sol_.data();
  const int* __restrict pinv = pinv_.data();
  const int* __restrict kp = ikp_.data();
  const int* __restrict ic = ic_.data();
  const double* __restrict e = ie_.data();
  const double* __restrict dd = id_.data();
  const double* __restrict rd = rd_.data();
  const double* __restrict cz = cz_.data();
  const int* __restrict eqc = eqc_.data();
  const int* __restrict eqkp = eqkp_.data();
  const double* __restrict eqv = eqv_.data();
  for (int k = 0; k < n_; ++k) x[pinv[k]] = -rd[k];
  for (int i = 0; i < nib_; ++i) x[kp[i]] -= e[i];
  for (int i = nib_; i < ni_; ++i) x[kp[i]] = dd[i] > 1.0 / kFreeRowW ? -e[i] / dd[i] : 0.0;
  for (int q = 0; q < neq_; ++q) x[eqkp[q]] = eqv[q] - cz[eqc[q]];
  SolveKkt();
  double* __restrict dz = dz_.data();
  double* __restrict dy = dyeq_.data();
  double check = 0.0;
  for (int k = 0; k < n_; ++k) {
    dz[k] = x[pinv[k]];
    check += dz[k];
  }
  for (int q = 0; q < neq_; ++q) {
    dy[q] = x[eqkp[q]];
    check += dy[q];
  }
  double* __restrict adz = iadz_.data();
  for (int i = 0; i < nib_; ++i) adz[i] = x[kp[i]];
  for (int i = nib_; i < ni_; ++i) adz[i] = ic[i] < n_ ? dz[ic[i]] : RowTimes(ic[i] - n_, dz);
  // The steps of the slacks and multipliers and the largest step that keeps them >= 0.
  double* __restrict inv_step = istep_.data();
  SideSteps(ni_, mask_lo_.data(), mask_up_.data(), mult_lo_.data(), mult_up_.data(), inv_slack_lo_.data(),
            inv_slack_up_.data(), inv_mult_lo_.data(), inv_mult_up_.data(), rpl_.data(), rpu_.data(), rcl_.data(),
            rcu_.data(), adz, step_slack_lo_.data(), step_slack_up_.data(), step_mult_lo_.data(), step_mult_up_.data(),
            inv_step);
  double m0 = 0.0, m1 = 0.0;
  int i = 0;
  for (; i + 1 < ni_; i += 2) {
    m0 = Larger(m0, inv_step[i]);
    m1 = Larger(m1, inv_step[i + 1]);
  }
  if (i < ni_) m0 = Larger(m0, inv_step[i]);
  const double inv_amax = Larger(m0, m1);
  amax_ = inv_amax > 0.0 ? 1.0 / inv_amax : std::numeric_limits<double>::infinity();
  return std::isfinite(check) && std::isfinite(inv_amax);
}

double SparseQpSolver::StepToBoundary(double fraction) const noexcept {
  return std::min(1.0, fraction * amax_);
}

double SparseQpSolver::AffineMu(double alpha) const noexcept {
  const double* tl = slack_lo_.data();
  const double* tu = slack_up_.data();
  const double* ll = mult_lo_.data();
  const double* lu = mult_up_.data();
  const double* dtl = step_slack_lo_.data();
  const double* dtu = step_slack_up_.data();
  const double* dll = step_mult_lo_.data();
  const double* dlu = step_mult_up_.data();
  double s = 0.0;
  for (int i = 0; i < ni_; ++i)
    s += (tl[i] + alpha * dtl[i]) * (ll[i] + alpha * dll[i]) + (tu[i] + alpha * dtu[i]) * (lu[i] + alpha * dlu[i]);
  return pairs_ > 0 ? s / pairs_ : 0.0;
}

void SparseQpSolver::TakeStep(double alpha) noexcept {
  z_ += alpha * dz_;
  slack_lo_.head(ni_) += alpha * step_slack_lo_.head(ni_);
  slack_up_.head(ni_) += alpha * step_slack_up_.head(ni_);
  mult_lo_.head(ni_) += alpha * step_mult_lo_.head(ni_);
  mult_up_.head(ni_) += alpha * step_mult_up_.head(ni_);
  yeq_.head(neq_) += alpha * dyeq_.head(neq_);
}

bool SparseQpSolver::Infeasible(double largest_multiplier) noexcept {
  // Farkas: y = lambda_u - lambda_l (and the equalities' y) with C'y ~ 0 and u'lambda_u -
  // l'lambda_l < 0 proves that no z satisfies the constraints.
  const double big = largest_multiplier;
  if (!(big >= 1e8)) return false;
  double support = 0.0;
  for (int q = 0; q < neq_; ++q) support += yeq_(q) * eqv_(q);
  for (int i = 0; i < ni_; ++i) support += mult_up_(i) * bound_up_(i) - mult_lo_(i) * bound_lo_(i);
  Eigen::VectorXd& cty = tmp_n_;
  Gradient(z_, ymult_, false, cty);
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
// the last whole stage (up to `staged`, the entries in whole stages) keeps its own; entries past
// the whole stages (a slack) keep theirs.
struct StageShift {
  int stage{0}, staged{0};
  StageShift(int count, int stage_size) noexcept
      : stage(stage_size > 0 ? stage_size : 0), staged(stage_size > 0 ? count / stage_size * stage_size : 0) {}
  int operator()(int k) const noexcept { return k + stage < staged ? k + stage : k; }
};
}  // namespace

void SparseQpSolver::InitialPoint(bool warm) noexcept {
  yeq_.setZero();
  const StageShift vars(n_, warm_stage_vars_), rows(m_, warm_stage_rows_);
  auto source = [&](int c) { return c < n_ ? vars(c) : n_ + rows(c - n_); };
  if (warm) {
    // The previous solution shifted by one stage; slacks from the new constraint values and
    // multipliers from the previous ones, kept off zero (an interior point started on the
    // boundary stalls): t >= kWarmFloor, lambda >= kWarmMu / t.
    for (int k = 0; k < n_; ++k) z_(k) = prev_z_(vars(k));
    ConstraintValues(z_, cz_);
    for (int q = 0; q < neq_; ++q) yeq_(q) = prev_y_(source(eqc_[static_cast<std::size_t>(q)]));
    for (int i = 0; i < ni_; ++i) {
      const int c = ic_[static_cast<std::size_t>(i)];
      const int src = source(c);
      if (mask_lo_(i) > 0.0) {
        slack_lo_(i) = std::max(cz_(c) - bound_lo_(i), kWarmFloor);
        mult_lo_(i) = std::max(prev_ll_(src), kWarmMu / slack_lo_(i));
      } else {
        slack_lo_(i) = 1.0;
        mult_lo_(i) = 0.0;
      }
      if (mask_up_(i) > 0.0) {
        slack_up_(i) = std::max(bound_up_(i) - cz_(c), kWarmFloor);
        mult_up_(i) = std::max(prev_lu_(src), kWarmMu / slack_up_(i));
      } else {
        slack_up_(i) = 1.0;
        mult_up_(i) = 0.0;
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
  for (int i = 0; i < ni_; ++i) {
    const double v = cz_(ic_[static_cast<std::size_t>(i)]);
    slack_lo_(i) = mask_lo_(i) > 0.0 ? std::max(v - bound_lo_(i), 1.0) : 1.0;
    slack_up_(i) = mask_up_(i) > 0.0 ? std::max(bound_up_(i) - v, 1.0) : 1.0;
    mult_lo_(i) = mask_lo_(i);
    mult_up_(i) = mask_up_(i);
  }
}

QpResult SparseQpSolver::Solve() noexcept {
  QpResult result;
  if (!set_up_) {
    result.status = QpStatus::kNotSetUp;
    return result;
  }
  bool infeasible = false;
  const bool bad = !BuildLists(&infeasible) || !g_.allFinite();
  yeq_.setZero();
  if (bad || infeasible) {
    warm_requested_ = false;
    z_.setZero();
    slack_lo_.setOnes();
    slack_up_.setOnes();
    mult_lo_.setZero();
    mult_up_.setZero();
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
  const double primal_tol = 0.1 * settings_.primal_tolerance;
  const double dual_tol = kDualTolerance * (1.0 + g_.lpNorm<Eigen::Infinity>());
  QpStatus status = QpStatus::kMaxIterations;
  int it = 0;
  for (;; ++it) {
    const Residuals r = ComputeResiduals();
    if (!std::isfinite(r.dual) || !std::isfinite(r.primal) || !std::isfinite(r.mu)) {
      status = QpStatus::kNumericalError;
      break;
    }
    if (r.primal <= primal_tol && r.dual <= dual_tol && r.complementarity <= kComplementarityTolerance) {
      status = QpStatus::kSolved;
      break;
    }
    if (Infeasible(r.largest_multiplier)) {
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
    if (pairs_ > 0) {
      const double mu_aff = AffineMu(StepToBoundary(1.0));
      double sigma = std::clamp(mu_aff / r.mu, 0.0, 1.0);
      sigma = sigma * sigma * sigma;
      // Corrector: centring plus the second-order term of the predictor.
      if (!Direction(true, sigma * r.mu)) {
        status = QpStatus::kNumericalError;
        break;
      }
    }
    const double fraction = r.mu >= kLongStepMuFloor ? std::max(kFractionToBoundary, 1.0 - r.mu) : kFractionToBoundary;
    TakeStep(pairs_ > 0 ? StepToBoundary(fraction) : 1.0);
  }
  *iterations = it;
  return status;
}

void SparseQpSolver::Finish(QpStatus status, int iterations, QpResult* result) noexcept {
  // Per-constraint slacks and multipliers (for the active set and the next warm start).
  c_tl_.setZero();
  c_tu_.setZero();
  c_ll_.setZero();
  c_lu_.setZero();
  for (int i = 0; i < ni_; ++i) {
    const int c = ic_[static_cast<std::size_t>(i)];
    c_tl_(c) = slack_lo_(i);
    c_tu_(c) = slack_up_(i);
    c_ll_(c) = mult_lo_(i);
    c_lu_(c) = mult_up_(i);
  }
  for (int k = 0; k < n_; ++k) {
    double v = std::isfinite(z_(k)) && status != QpStatus::kNumericalError ? z_(k) : 0.0;
    v = std::min(std::max(v, lo_(k)), hi_(k));  // lb <= ub unless infeasible
    if (!std::isfinite(v)) v = 0.0;
    solution_(k) = v;
  }
  ymult_.setZero();
  for (int q = 0; q < neq_; ++q) ymult_(eqc_[static_cast<std::size_t>(q)]) = yeq_(q);
  int active = 0;
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    double y;
    ActiveSide side = ActiveSide::kInactive;
    if (is_eq_[k]) {
      y = ymult_(c);
      side = y >= 0.0 ? ActiveSide::kUpper : ActiveSide::kLower;
    } else {
      y = c_lu_(c) - c_ll_(c);
      if (has_u_[k] && c_lu_(c) > c_tu_(c)) side = ActiveSide::kUpper;
      else if (has_l_[k] && c_ll_(c) > c_tl_(c)) side = ActiveSide::kLower;
    }
    if (status == QpStatus::kNumericalError || !std::isfinite(y)) y = 0.0;
    multipliers_(c) = y;
    active_set_[k] = side;
    active += side != ActiveSide::kInactive ? 1 : 0;
  }
  // The warm start of a later ShiftWarmStart(): this iterate when it is a usable one.
  have_prev_ = (status == QpStatus::kSolved || status == QpStatus::kMaxIterations) && z_.allFinite() &&
               yeq_.head(neq_).allFinite() && slack_lo_.head(ni_).allFinite() && slack_up_.head(ni_).allFinite() &&
               mult_lo_.head(ni_).allFinite() && mult_up_.head(ni_).allFinite();
  if (have_prev_) {
    prev_z_ = z_;
    prev_y_ = ymult_;
    prev_ll_ = c_ll_;
    prev_lu_ = c_lu_;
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
