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
  y_work_.assign(nk, 0.0);
  w_diag_.setZero(nk_);

  const auto nc = static_cast<std::size_t>(nc_);
  has_l_.assign(nc, 0);
  has_u_.assign(nc, 0);
  is_eq_.assign(nc, 0);
  for (Eigen::VectorXd* v : {&l_eff_, &u_eff_, &y_, &cz_, &tl_, &tu_, &ll_, &lu_, &rpl_, &rpu_, &dy_,
                             &dtl_, &dtu_, &dll_, &dlu_, &e_, &dd_, &rcl_, &rcu_, &corr_,
                             &atl_, &atu_, &all_, &alu_, &ymult_}) {
    v->setZero(nc_);
  }
  for (Eigen::VectorXd* v : {&z_, &rd_, &dz_, &tmp_n_}) v->setZero(n_);
  for (Eigen::VectorXd* v : {&rhs_, &sol_, &res_, &tmp_k_, &perm_x_, &true_diag_}) v->setZero(nk_);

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
  // D per constraint from the current slacks and multipliers.
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    double d = 0.0;
    if (has_l_[k]) d += ll_(c) / tl_(c);
    if (has_u_[k]) d += lu_(c) / tu_(c);
    dd_(c) = d;
  }
  for (int k = 0; k < n_; ++k) {
    const double h = h_val_[static_cast<std::size_t>(h_col_[static_cast<std::size_t>(k) + 1] - 1)];
    const double box = slot_of_[static_cast<std::size_t>(k)] < 0 ? dd_(k) : 0.0;
    const int pos = diag_pos_[static_cast<std::size_t>(k)];
    k_val_[static_cast<std::size_t>(pos)] = h + box + kPrimalReg;
    true_diag_(pinv_[static_cast<std::size_t>(k)]) = h + box;
  }
  for (int s = 0; s < nk_ - n_; ++s) {
    const int c = slot_constraint_[static_cast<std::size_t>(s)];
    const auto ck = static_cast<std::size_t>(c);
    double w_reg, w_true;
    if (is_eq_[ck]) {
      w_reg = kDualReg;
      w_true = 0.0;
    } else if (dd_(c) > 1.0 / kFreeRowW) {
      w_reg = w_true = 1.0 / dd_(c);
    } else {
      w_reg = w_true = kFreeRowW;
    }
    const int orig = n_ + s;
    k_val_[static_cast<std::size_t>(diag_pos_[static_cast<std::size_t>(orig)])] = -w_reg;
    true_diag_(pinv_[static_cast<std::size_t>(orig)]) = -w_true;
  }
  const int done = ldl_numeric(nk_, k_col_.data(), k_row_.data(), k_val_.data(), lp_.data(),
                               parent_.data(), lnz_.data(), li_.data(), lx_.data(), d_.data(),
                               y_work_.data(), pattern_.data(), flag_.data(), nullptr, nullptr);
  factor_ok_ = done == nk_;
}

void SparseQpSolver::KktTimes(const Eigen::VectorXd& x, Eigen::VectorXd& out) const noexcept {
  // Permuted space, unregularized diagonal.
  out.setZero();
  for (int j = 0; j < nk_; ++j) {
    for (int p = k_col_[static_cast<std::size_t>(j)]; p < k_col_[static_cast<std::size_t>(j) + 1]; ++p) {
      const int i = k_row_[static_cast<std::size_t>(p)];
      if (i == j) {
        out(j) += true_diag_(j) * x(j);
      } else {
        const double v = k_val_[static_cast<std::size_t>(p)];
        out(i) += v * x(j);
        out(j) += v * x(i);
      }
    }
  }
}

void SparseQpSolver::SolveKkt(Eigen::VectorXd& rhs_sol) noexcept {
  // perm_x_ = P b; x = K_reg^-1 P b; refine against K_true; rhs_sol = P' x.
  for (int k = 0; k < nk_; ++k) perm_x_(k) = rhs_sol(perm_[static_cast<std::size_t>(k)]);
  sol_ = perm_x_;
  ldl_lsolve(nk_, sol_.data(), lp_.data(), li_.data(), lx_.data());
  ldl_dsolve(nk_, sol_.data(), d_.data());
  ldl_ltsolve(nk_, sol_.data(), lp_.data(), li_.data(), lx_.data());
  const double scale = 1.0 + perm_x_.lpNorm<Eigen::Infinity>();
  for (int step = 0; step < kRefinementSteps; ++step) {
    KktTimes(sol_, res_);
    res_ = perm_x_ - res_;
    if (res_.lpNorm<Eigen::Infinity>() <= 1e-14 * scale) break;
    ldl_lsolve(nk_, res_.data(), lp_.data(), li_.data(), lx_.data());
    ldl_dsolve(nk_, res_.data(), d_.data());
    ldl_ltsolve(nk_, res_.data(), lp_.data(), li_.data(), lx_.data());
    sol_ += res_;
  }
  for (int k = 0; k < nk_; ++k) rhs_sol(perm_[static_cast<std::size_t>(k)]) = sol_(k);
}

bool SparseQpSolver::Direction(const Eigen::VectorXd& rc_l, const Eigen::VectorXd& rc_u) noexcept {
  // e_c: dy_c = D_c (a_c dz) + e_c for an inequality.
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    double e = 0.0;
    if (!is_eq_[k]) {
      if (has_u_[k]) e += (rc_u(c) - lu_(c) * rpu_(c)) / tu_(c);
      if (has_l_[k]) e -= (rc_l(c) - ll_(c) * rpl_(c)) / tl_(c);
    }
    e_(c) = e;
  }
  for (int k = 0; k < n_; ++k)
    rhs_(k) = -rd_(k) - (slot_of_[static_cast<std::size_t>(k)] < 0 ? e_(k) : 0.0);
  for (int s = 0; s < nk_ - n_; ++s) {
    const int c = slot_constraint_[static_cast<std::size_t>(s)];
    const auto ck = static_cast<std::size_t>(c);
    double f;
    if (is_eq_[ck]) f = l_eff_(c) - cz_(c);
    else if (dd_(c) > 1.0 / kFreeRowW) f = -e_(c) / dd_(c);
    else f = 0.0;
    rhs_(n_ + s) = f;
  }
  SolveKkt(rhs_);
  dz_ = rhs_.head(n_);
  ConstraintValues(dz_, corr_);  // a_c dz
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    const int s = slot_of_[k];
    const double adz = corr_(c);
    dy_(c) = s >= 0 ? rhs_(n_ + s) : dd_(c) * adz + e_(c);
    if (is_eq_[k]) continue;
    if (has_l_[k]) {
      dtl_(c) = adz + rpl_(c);
      dll_(c) = (rc_l(c) - ll_(c) * dtl_(c)) / tl_(c);
    }
    if (has_u_[k]) {
      dtu_(c) = -adz + rpu_(c);
      dlu_(c) = (rc_u(c) - lu_(c) * dtu_(c)) / tu_(c);
    }
  }
  return dz_.allFinite() && dy_.allFinite();
}

double SparseQpSolver::StepToBoundary(double fraction) const noexcept {
  double alpha = 1.0 / fraction;
  auto limit = [&alpha](double v, double dv) {
    if (dv < 0.0) alpha = std::min(alpha, -v / dv);
  };
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    if (is_eq_[k]) continue;
    if (has_l_[k]) {
      limit(tl_(c), dtl_(c));
      limit(ll_(c), dll_(c));
    }
    if (has_u_[k]) {
      limit(tu_(c), dtu_(c));
      limit(lu_(c), dlu_(c));
    }
  }
  return std::min(1.0, fraction * alpha);
}

bool SparseQpSolver::Infeasible() noexcept {
  // Farkas: y = lambda_u - lambda_l (and the equalities' y) with C'y ~ 0 and u'lambda_u -
  // l'lambda_l < 0 proves that no z satisfies the constraints.
  double big = 0.0;
  for (int c = 0; c < nc_; ++c) big = std::max({big, std::abs(ymult_(c))});
  if (big < 1e8) return false;
  double support = 0.0;
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    if (is_eq_[k]) {
      support += ymult_(c) * l_eff_(c);
      continue;
    }
    if (has_u_[k]) support += lu_(c) * u_eff_(c);
    if (has_l_[k]) support -= ll_(c) * l_eff_(c);
  }
  Eigen::VectorXd& cty = tmp_n_;
  cty.setZero();
  AddCTranspose(ymult_, cty);
  return cty.lpNorm<Eigen::Infinity>() <= 1e-6 * big && support < -1e-6 * big;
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
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    double l = lo_(c), u = hi_(c);
    if (std::isnan(l) || std::isnan(u)) bad = true;
    if (l > u) infeasible = true;
    is_eq_[k] = 0;
    if (l == u && std::isfinite(l)) {
      if (slot_of_[k] >= 0) {
        is_eq_[k] = 1;
      } else {  // fixed after Setup without a slot: a thin interval inside the tolerance
        l -= 0.25 * settings_.primal_tolerance;
        u += 0.25 * settings_.primal_tolerance;
      }
    }
    l_eff_(c) = l;
    u_eff_(c) = u;
    has_l_[k] = !is_eq_[k] && l > -kInf;
    has_u_[k] = !is_eq_[k] && u < kInf;
  }
  if (bad || infeasible) {
    z_.setZero();
    tl_.setZero();
    tu_.setZero();
    ll_.setZero();
    lu_.setZero();
    y_.setZero();
    Finish(bad ? QpStatus::kNumericalError : QpStatus::kInfeasible, 0, &result);
    return result;
  }

  // Infeasible start: z = 0 moved into the box, unit slacks at least, unit multipliers.
  int pairs = 0;
  for (int k = 0; k < n_; ++k) {
    double v = 0.0;
    if (has_l_[static_cast<std::size_t>(k)] && has_u_[static_cast<std::size_t>(k)]) {
      if (v <= l_eff_(k) || v >= u_eff_(k)) v = 0.5 * (l_eff_(k) + u_eff_(k));
    } else if (has_l_[static_cast<std::size_t>(k)] && v <= l_eff_(k)) {
      v = l_eff_(k) + 1.0;
    } else if (has_u_[static_cast<std::size_t>(k)] && v >= u_eff_(k)) {
      v = u_eff_(k) - 1.0;
    }
    z_(k) = v;
  }
  ConstraintValues(z_, cz_);
  y_.setZero();
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    tl_(c) = has_l_[k] ? std::max(cz_(c) - l_eff_(c), 1.0) : 0.0;
    tu_(c) = has_u_[k] ? std::max(u_eff_(c) - cz_(c), 1.0) : 0.0;
    ll_(c) = has_l_[k] ? 1.0 : 0.0;
    lu_(c) = has_u_[k] ? 1.0 : 0.0;
    pairs += (has_l_[k] ? 1 : 0) + (has_u_[k] ? 1 : 0);
  }
  dtl_.setZero();
  dtu_.setZero();
  dll_.setZero();
  dlu_.setZero();

  const int cap = settings_.max_iterations > 0 ? settings_.max_iterations : kDefaultIterationCap;
  const double primal_tol = 0.1 * settings_.primal_tolerance;
  const double dual_tol = kDualTolerance * (1.0 + g_.lpNorm<Eigen::Infinity>());
  QpStatus status = QpStatus::kMaxIterations;
  int it = 0;
  for (;; ++it) {
    // Residuals at the current iterate.
    ConstraintValues(z_, cz_);
    double rp = 0.0, comp = 0.0, mu = 0.0;
    for (int c = 0; c < nc_; ++c) {
      const auto k = static_cast<std::size_t>(c);
      if (is_eq_[k]) {
        ymult_(c) = y_(c);
        rp = std::max(rp, std::abs(cz_(c) - l_eff_(c)));
        continue;
      }
      ymult_(c) = lu_(c) - ll_(c);
      if (has_l_[k]) {
        rpl_(c) = cz_(c) - l_eff_(c) - tl_(c);
        rp = std::max(rp, std::abs(rpl_(c)));
        comp = std::max(comp, tl_(c) * ll_(c));
        mu += tl_(c) * ll_(c);
      }
      if (has_u_[k]) {
        rpu_(c) = u_eff_(c) - cz_(c) - tu_(c);
        rp = std::max(rp, std::abs(rpu_(c)));
        comp = std::max(comp, tu_(c) * lu_(c));
        mu += tu_(c) * lu_(c);
      }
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
    for (int c = 0; c < nc_; ++c) {
      rcl_(c) = -tl_(c) * ll_(c);
      rcu_(c) = -tu_(c) * lu_(c);
    }
    if (!Direction(rcl_, rcu_)) {
      status = QpStatus::kNumericalError;
      break;
    }
    double sigma = 0.0;
    if (pairs > 0) {
      const double a = StepToBoundary(1.0);
      double mu_aff = 0.0;
      for (int c = 0; c < nc_; ++c) {
        const auto k = static_cast<std::size_t>(c);
        if (is_eq_[k]) continue;
        if (has_l_[k]) mu_aff += (tl_(c) + a * dtl_(c)) * (ll_(c) + a * dll_(c));
        if (has_u_[k]) mu_aff += (tu_(c) + a * dtu_(c)) * (lu_(c) + a * dlu_(c));
      }
      mu_aff /= pairs;
      sigma = std::clamp(mu_aff / mu, 0.0, 1.0);
      sigma = sigma * sigma * sigma;
      atl_ = dtl_;
      atu_ = dtu_;
      all_ = dll_;
      alu_ = dlu_;
      // Corrector: centring plus the second-order term of the predictor.
      for (int c = 0; c < nc_; ++c) {
        rcl_(c) = -tl_(c) * ll_(c) - atl_(c) * all_(c) + sigma * mu;
        rcu_(c) = -tu_(c) * lu_(c) - atu_(c) * alu_(c) + sigma * mu;
      }
      if (!Direction(rcl_, rcu_)) {
        status = QpStatus::kNumericalError;
        break;
      }
    }
    const double alpha = pairs > 0 ? StepToBoundary(kFractionToBoundary) : 1.0;
    z_ += alpha * dz_;
    for (int c = 0; c < nc_; ++c) {
      const auto k = static_cast<std::size_t>(c);
      if (is_eq_[k]) {
        y_(c) += alpha * dy_(c);
        continue;
      }
      if (has_l_[k]) {
        tl_(c) += alpha * dtl_(c);
        ll_(c) += alpha * dll_(c);
      }
      if (has_u_[k]) {
        tu_(c) += alpha * dtu_(c);
        lu_(c) += alpha * dlu_(c);
      }
    }
  }
  Finish(status, it, &result);
  return result;
}

void SparseQpSolver::Finish(QpStatus status, int iterations, QpResult* result) noexcept {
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
