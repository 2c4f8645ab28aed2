#pragma once
// "sparse": an interior-point QP backend whose linear algebra is SuiteSparse's LDL (Davis 2005),
// for QPs with sparse H and A, such as the sparse (non-condensed) MPC of sparse_mpc.hpp.
//
// Problem and conventions: those of qp_problem.hpp, with H and A held as sparse matrices
// (SparseQpData). A general row with lbA == ubA is an equality (the MPC's dynamics).
//
// Method: Mehrotra's predictor-corrector primal-dual interior point with an infeasible start.
// Every finite side of an inequality gets a slack t >= 0 and a multiplier lambda >= 0
// (a_c z - l_c = t_l, u_c - a_c z = t_u); the multiplier of qp_problem.hpp is y_c = lambda_u -
// lambda_l. Each iteration solves one quasi-definite KKT system twice (predictor and corrector):
//
//   [ H + rho I + D_box    S'  ] [dz]   [ . ]      D_box: lambda/t of the bounds, on the diagonal
//   [ S                   -W   ] [dy] = [ . ]      S:     the general rows (and bounds fixed at Setup)
//
// with W = 1/(lambda_l/t_l + lambda_u/t_u) for an inequality row and W = delta (a small
// regularization) for an equality. The matrix has the same pattern at every iteration (only its
// diagonal changes), so Setup orders it once (AMD; for a banded matrix, whose AMD order is one
// chain from one end of the horizon to the other, the same chain taken from both ends at once,
// interleaved: same fill, half the elimination tree's height, so the processor overlaps the two
// halves), permutes it once, runs ldl_symbolic once (elimination tree, column counts, the
// factor's storage) and records the nonzero pattern of each row of L that ldl_numeric would find
// by walking the elimination tree at every call; Solve fills the diagonal and replays
// ldl_numeric's arithmetic on that pattern (NumericFactor; the same factor, tests/sparse compare
// it with ldl_numeric's), then the triangular solves of ldl_lsolve/dsolve/ltsolve fused into two
// gather passes (L by rows forward, by columns backward with D^-1), all in preallocated arrays.
// The inequality constraints are held as a list (structure of arrays, both sides per entry, an
// infinite side masked) so that every per-iteration pass is one branch-free loop. Quasi-definiteness makes the LDL' factor exist for any symmetric ordering
// (Vanderbei 1995), so no pivoting is needed. The regularization rho = 1e-10, delta = 1e-9 is
// left in the directions (the residuals are always computed exactly); only a solve that broke
// down numerically is repeated, cold, with iterative refinement against the unregularized matrix.
//
// For the sparse MPC the matrix is block-tridiagonal in stage order (the slack of the soft limits
// adds one dense row, which AMD orders last): the factorization and the solves cost O(N) per
// iteration, and the iteration count grows slowly with N.
//
// Solve() allocates nothing (allocation_free() is true; tests/sparse proves it). It starts cold
// unless ShiftWarmStart() asked for the previous iterate shifted by one stage (the sparse MPC
// does, tick to tick).
//
// Termination: kSolved when the primal residual <= QpSettings::primal_tolerance / 10, the dual
// residual <= kDualTolerance (1 + |g|) and every complementarity product <=
// kComplementarityTolerance; a warm-started solve not done within kWarmIterationBudget restarts
// cold;
// kInfeasible for lb > ub, lbA > ubA, or when the diverging multipliers form a Farkas certificate;
// kMaxIterations at the cap (QpSettings::max_iterations, or kDefaultIterationCap when 0): the
// solution is the last iterate clipped to the box; kNumericalError for non-finite data or a failed
// factorization (zero pivot): the solution is 0 clipped to the box.
//
// The active set reported: a side is active when its multiplier exceeds its slack (the
// complementarity partition at the solution); equalities are always active.
// QpResult::iterations counts interior-point iterations.

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include <vector>

#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc {

/// The QP family of qp_problem.hpp with sparse H (symmetric: both triangles, or only the upper
/// one, are accepted; the upper triangle is used) and sparse A.
struct SparseQpData {
  Eigen::SparseMatrix<double> H;  // n x n
  Eigen::VectorXd g;              // n
  Eigen::VectorXd lb, ub;         // n
  Eigen::SparseMatrix<double> A;  // m x n
  Eigen::VectorXd lbA, ubA;       // m

  QpDims dims() const { return {static_cast<int>(H.rows()), static_cast<int>(A.rows())}; }
};

/// Throws std::invalid_argument naming the field for mismatched sizes, non-finite H or A, NaN
/// vectors. (Positive definiteness is not checked: a singular H shows as kNumericalError.)
void ValidateSparseQpData(const SparseQpData& qp);
/// The dense QP as sparse matrices (exact zeros dropped).
SparseQpData ToSparse(const QpData& qp);
/// 0.5 z'Hz + g'z with H's upper triangle.
double SparseQpObjective(const SparseQpData& qp, const Eigen::VectorXd& z);

class SparseQpSolver final : public QpSolver {
 public:
  SparseQpSolver() = default;
  explicit SparseQpSolver(const QpSettings& settings) { settings_ = settings; }
  ~SparseQpSolver() override = default;

  static constexpr const char* kName = "sparse";
  static bool available() noexcept { return true; }
  static constexpr int kDefaultIterationCap = 100;
  /// Iterations a warm-started solve gets before it restarts cold (within the cap).
  static constexpr int kWarmIterationBudget = 25;
  static constexpr double kDualTolerance = 1e-9;
  static constexpr double kComplementarityTolerance = 1e-10;

  std::string_view name() const noexcept override { return kName; }
  bool allocation_free() const noexcept override { return true; }

  /// The dense QP through ToSparse() (works for any QP; fast only when H and A are sparse).
  void Setup(const QpData& qp) override;
  /// Validates, orders, permutes and analyses the KKT pattern, sizes every buffer.
  void Setup(const SparseQpData& qp);
  bool UpdateVectors(const Eigen::Ref<const Eigen::VectorXd>& g,
                     const Eigen::Ref<const Eigen::VectorXd>& lb,
                     const Eigen::Ref<const Eigen::VectorXd>& ub,
                     const Eigen::Ref<const Eigen::VectorXd>& lbA,
                     const Eigen::Ref<const Eigen::VectorXd>& ubA) noexcept override;
  QpResult Solve() noexcept override;
  /// Warm start of the next Solve(): the last usable iterate (solution, slacks, multipliers)
  /// shifted by one stage of a stage-major layout (entry k takes the old k + stage_vars, or
  /// k + stage_rows for rows; the last whole stage and any entries past the whole stages, such as
  /// a slack, keep their own), slacks and multipliers kept off zero. Ignored without a usable
  /// previous iterate. ShiftWarmStart(0, 0) restarts from the last iterate unshifted.
  void ShiftWarmStart(int stage_vars, int stage_rows) noexcept override;
  void ClearWarmStart() noexcept override { warm_requested_ = false; }

  /// The KKT matrix's dimension and the nonzeros of its LDL' factor (for the docs and tests).
  int kkt_dimension() const noexcept { return nk_; }
  int factor_nonzeros() const noexcept { return lp_.empty() ? 0 : lp_.back(); }
  /// For the tests (allocates): factors the KKT matrix at the last iterate (after a Solve()) with
  /// the replayed factorization and with SuiteSparse's ldl_numeric; the largest relative
  /// difference of L's and D's entries (infinity when L's row pattern differs or either fails).
  double ReferenceFactorDifference();
  /// For the bench: one numeric factorization of the KKT matrix at the last iterate, either the
  /// replay that Solve() uses or SuiteSparse's ldl_numeric into arrays of its own (sized at Setup).
  /// False when it breaks down or there is nothing set up.
  bool FactorAtLastIterate(bool with_ldl_numeric) noexcept;

 private:
  // Per Solve(): which sides of each constraint are finite; the inequality and equality lists.
  // Returns false for NaN bounds; *infeasible for lb > ub.
  bool BuildLists(bool* infeasible) noexcept;
  void RebuildLists() noexcept;
  // Setup's phases, in order.
  struct UpperTriangle {  // a symmetric matrix's upper triangle by columns
    std::vector<int> col, row;
    std::vector<double> val;
  };
  struct KktEntry {  // one entry of the KKT matrix's upper triangle, with its fixed value
    int row, col;
    double value;
  };
  UpperTriangle StoreHessian(const Eigen::SparseMatrix<double>& H);  // also hs_*, h_diag_
  void StoreConstraints(const Eigen::SparseMatrix<double>& A);       // a_*, at_*
  void AssignSlots();                                                // slot_*, nk_
  std::vector<KktEntry> KktPattern(const UpperTriangle& upper) const;
  void OrderAmd(const std::vector<KktEntry>& entries);               // perm_
  // The KKT pattern permuted by `perm` into k_*, and ldl_symbolic on it: L's nonzeros, and the
  // elimination tree's height into *height.
  int Analyse(const std::vector<KktEntry>& entries, const std::vector<int>& perm, int* height);
  void ChooseOrdering(const std::vector<KktEntry>& entries);         // AMD's, or the two-ended one
  void AllocateFactor();
  void RecordFactorSchedule();                                       // sched_*, li_
  void AllocateIterates();
  void Factor() noexcept;  // fills the diagonal from t, lambda and factors; sets factor_ok_
  bool NumericFactor() noexcept;  // LDL' of k_val_ on the recorded pattern
  void SolveKkt() noexcept;  // sol_: P b in, P K^-1 b out (refined when refine_)
  void SolveWithFactor(double* x) const noexcept;  // x <- (L D L')^-1 x
  void KktTimes(const Eigen::VectorXd& x, Eigen::VectorXd& out) const noexcept;  // unregularized
  void ConstraintValues(const Eigen::VectorXd& z, Eigen::VectorXd& out) const noexcept;  // C z
  double RowTimes(int row, const double* z) const noexcept;  // A(row, :) z
  // out = H z + g + C'y (with_h_g) or C'y.
  void Gradient(const Eigen::VectorXd& z, const Eigen::VectorXd& y, bool with_h_g, Eigen::VectorXd& out) const noexcept;
  void HTimes(const Eigen::VectorXd& z, Eigen::VectorXd& out) const noexcept;
  struct Residuals {
    double primal{0.0}, dual{0.0}, complementarity{0.0}, mu{0.0}, largest_multiplier{0.0};
  };
  Residuals ComputeResiduals() noexcept;  // at the current iterate: fills rpl_, rpu_, ymult_, rd_
  // The Newton direction of the predictor, or of the corrector with centring sigma_mu: fills
  // rcl_/rcu_, dz_, dyeq_, step_slack_lo_/up_, step_mult_lo_/up_ and amax_. Returns false on a
  // non-finite result.
  bool Direction(bool corrector, double sigma_mu) noexcept;
  double AffineMu(double alpha) const noexcept;  // mean complementarity after the predictor's step
  void TakeStep(double alpha) noexcept;
  void InitialPoint(bool warm) noexcept;  // cold, or the shifted previous iterate
  QpStatus Iterate(bool warm, int cap, int* iterations) noexcept;  // from InitialPoint(warm)
  double StepToBoundary(double fraction) const noexcept;
  bool Infeasible(double largest_multiplier) noexcept;
  void Finish(QpStatus status, int iterations, QpResult* result) noexcept;

  bool set_up_{false};
  int n_{0}, m_{0}, nc_{0};  // variables, rows, constraints (n + m)
  int nk_{0};                // KKT dimension n + slots
  // H, both triangles, by rows (the gather form of H z) and its diagonal; A by rows (CSR) and by
  // columns (A' by rows, the gather form of A'y).
  std::vector<int> hs_start_, hs_col_;
  std::vector<double> hs_val_, h_diag_;
  std::vector<int> a_start_, a_col_;
  std::vector<double> a_val_;
  std::vector<int> at_start_, at_row_;
  std::vector<double> at_val_;
  Eigen::VectorXd g_, lo_, hi_;  // size nc: bounds then rows
  // Slots: the constraints that own a row of the KKT matrix (every general row, the bounds fixed
  // at Setup). slot_of_[c] is c's slot or -1.
  std::vector<int> slot_constraint_, slot_of_;

  // The permuted upper-triangular KKT matrix (CSC) and the positions of its entries.
  std::vector<int> perm_, pinv_;  // new index -> original, original -> new
  std::vector<int> k_col_, k_row_;
  std::vector<double> k_val_;
  std::vector<int> diag_pos_;     // original index -> position of its diagonal in k_val_
  std::vector<double> diag_reg_;  // per permuted index: the regularization in its diagonal
  // LDL's factor and workspace (sized by ldl_symbolic at Setup).
  std::vector<int> lp_, parent_, lnz_, li_, pattern_, flag_;
  // ldl_numeric's own outputs and workspace (ReferenceFactorDifference, FactorAtLastIterate).
  std::vector<int> ref_lnz_, ref_li_;
  std::vector<double> ref_lx_, ref_d_, ref_y_;
  std::vector<double> lx_, d_, inv_d_, y_work_;
  // Row k of L: entries sched_col_[q] (the column i) at positions sched_pos_[q] of lx_, for q in
  // [sched_start_[k], sched_start_[k + 1]), in ldl_numeric's order; l_row_[q] the same values in
  // this row order (the forward solve reads L by rows, the backward one by columns).
  std::vector<int> sched_start_, sched_col_, sched_pos_;
  std::vector<double> l_row_;
  bool factor_ok_{false};
  Eigen::VectorXd true_diag_;  // the unregularized diagonal, permuted (for the refinement)

  // Per constraint c (size nc): which sides are finite this solve, its effective bounds.
  std::vector<char> has_l_, has_u_, is_eq_;
  std::vector<unsigned char> kind_;  // finite lower (1), finite upper (2), fixed (4): the lists' key
  bool lists_valid_{false};
  Eigen::VectorXd l_eff_, u_eff_;
  // The inequality list (structure of arrays, capacity nc): every inequality constraint with a
  // finite side, and the free rows (which own a slot). Entries [0, nib_) are bounds whose D goes
  // on their variable's diagonal, entries [nib_, ni_) own a slot row (-1/D on its diagonal). Each
  // has a lower and an upper side, t_l = a_c z - l >= 0 and t_u = u - a_c z >= 0 with multipliers
  // lambda_l, lambda_u; an infinite side is masked (mask 0, bound 0, t = 1, lambda = 0) so that
  // every pass runs branch-free over all entries.
  int ni_{0}, nib_{0}, pairs_{0};
  std::vector<int> ic_, ikp_, idiag_;  // constraint; its KKT index (permuted); its diagonal in k_val_
  Eigen::VectorXd bound_hdiag_;                // bounds: H's diagonal + rho (the fixed part of the diagonal)
  Eigen::VectorXd bound_lo_, bound_up_, mask_lo_, mask_up_;  // bounds and masks of the sides
  Eigen::VectorXd slack_lo_, slack_up_, mult_lo_, mult_up_;  // slacks and multipliers
  Eigen::VectorXd inv_slack_lo_, inv_slack_up_, inv_mult_lo_, inv_mult_up_;  // their inverses (of this iteration)
  Eigen::VectorXd step_slack_lo_, step_slack_up_, step_mult_lo_, step_mult_up_;  // the direction
  Eigen::VectorXd rpl_, rpu_, rcl_, rcu_;  // primal residuals, complementarity right-hand sides
  Eigen::VectorXd id_, ie_, iadz_, istep_;  // D = sum lambda / t, e (see Direction), a_c dz, 1 / step
  // The equality list: constraint, KKT index, value, multiplier and its step.
  int neq_{0};
  std::vector<int> eqc_, eqkp_;
  Eigen::VectorXd eqv_, yeq_, dyeq_;
  double amax_{0.0};     // the largest step to the boundary of the last direction
  bool refine_{false};   // iterative refinement of the KKT solves (the retry after a breakdown)
  Eigen::VectorXd z_, cz_, rd_, dz_, tmp_n_;
  Eigen::VectorXd sol_, res_, perm_x_;
  Eigen::VectorXd ymult_;  // multipliers in the convention of qp_problem.hpp (size nc)
  // Per constraint, at Finish: slacks and multipliers of the sides (the active set).
  Eigen::VectorXd c_tl_, c_tu_, c_ll_, c_lu_;
  // The last usable iterate, per constraint (for ShiftWarmStart).
  bool have_prev_{false}, warm_requested_{false};
  int warm_stage_vars_{0}, warm_stage_rows_{0};
  Eigen::VectorXd prev_z_, prev_y_, prev_ll_, prev_lu_;
};

}  // namespace rigmpc
