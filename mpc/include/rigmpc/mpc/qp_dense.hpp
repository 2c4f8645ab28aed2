#pragma once
// "dense": the real-time QP solver written for the condensed MPC (qp_problem.hpp). A dual active-set
// method in Schur-complement form, in the family of Goldfarb-Idnani and DAQP (Arnstrom, Bemporad,
// Axehill 2022).
//
// Setup (allocates, may throw): the Cholesky factor of H, H^-1 and G = H^-1 C' = [H^-1, H^-1 A']
// (n x (n + m)); A is also stored row-compressed (the rate-limit rows have two entries).
//
// Solve (noexcept, no allocation): z_unc = -H^-1 g, one matrix-vector product. If z_unc is
// feasible it is the solution (the common steady-state tick). Otherwise the method works on the
// dual of the QP, min_y 0.5 y'(C H^-1 C')y - y'(C z_unc - b) over sign-constrained y, as a primal
// active-set method: for the working set W the primal is z = z_unc - G_W y_W and the equality
// subproblem is (C_W H^-1 C_W') y_W = C_W z_unc - b_W. For bound rows that Schur matrix is a
// submatrix of H^-1 and every other entry is a (sparse) row of A times a column of G, so it is
// never formed: its Cholesky factor is updated by one row per change (append O(|W|^2), delete by
// Givens rotations O(|W|^2)). Each iteration either
//   - removes the blocking constraint when the subproblem's multipliers have a wrong sign (a step
//     toward them as far as the signs allow), or
//   - adds the most violated constraint; when its row depends on the working set (a row parallel
//     to a bound, more than n active), it takes the dual ray step that frees a blocking constraint,
//     and reports kInfeasible when nothing blocks (the dual is unbounded).
// The dual objective decreases at every non-degenerate step, so the method terminates at the
// exact KKT point (up to rounding; primal tolerance QpSettings::primal_tolerance). Equalities
// (lb == ub) never leave the working set.
//
// Warm start: SetWarmStart()/ShiftWarmStart() seed W with a previous active set. Hot start: the
// factor of the previous solve's working set is kept and moved to the seed by removals and appends
// (dependent rows are skipped; rebuilt when the deletions would cost more than the rebuild), so an
// unchanged set costs no factorization. The iteration starts from y = 0, which is dual feasible
// for any W. Box QPs (m = 0, the MPC's default) also take batches: with an empty seed every bound
// that z_unc violates joins W at once, and after each full step every violated bound joins at
// once (at most DenseQpOptions::batch_rounds rounds, then one at a time, so the usual termination argument
// applies). Six or more rows are appended in one blocked factor update (UpdatableCholesky::
// AppendBlock). With general rows batches were measured to add changes, and are off.
//
// Two forms of the same iteration (box QPs): the Schur factor above costs O(|W|^2) a change and
// O(|W|^3) to build, which dominates when most bounds are active (a saturated transient: 30 of
// 40 at N = 20). For box rows M_W^-1 = H_WW - H_WF H_FF^-1 H_FW (F: the free variables), so the
// same subproblem is z_W = b_W, H_FF z_F = -(g + H z_W)_F, y*_W = -(g + H z)_W, on a Cholesky
// factor of H_FF (O(|F|^2) a change, O(|F|^3) to build). The free form takes over when |W|
// exceeds 0.6 n (within a solve it stays); a solve starts in the dual form when its warm set
// has fewer than 0.35 n rows. Same iterates, same termination, same results (tests compare the
// forms); with general rows only the dual form.
//
// Saturation test (box QPs with QpData::stage_vars): a solve whose working set is empty after the
// warm start (cold, or the last tick was unconstrained) and whose z_unc leaves the box at stage 0
// in every input channel (a large step from rest: every move at its limit is the likely answer)
// first tries z = that bound in every stage: one product H z, and when every multiplier
// -(g + H z)_i has its side's sign, z is the KKT point (W = all bounds, an empty free set) and the
// solve ends there. Otherwise it costs that product and the method runs as usual. (On the N = 20
// closed-loop sequence it answers the first tick of the -6 -> 6 V scenario, 35 appends and 8
// subproblems otherwise.)
//
// Subproblem: u = L^-1 r_W is kept through every append (one entry) and removal (the deletion's
// Givens rotations), so each step is one back substitution for y* plus the primal update
// z = z_unc - G_W y* (O(|W|^2 + n |W|)); no refactorization after a change.
//
// Iteration cap and time budget: active-set methods have no useful polynomial worst-case bound
// (Klee-Minty-like sequences exist), so the cap comes from a time budget: 1 ms of the 5 ms tick
// for the QP. The default cap charges each working-set change an upper bound on its cost at the
// working-set size w it reaches, and stops when the next change would not fit in what is left:
//   fixed part        t0(n)      = 1.6 (0.3 + 0.0002 n^2 + 0.02 m + 0.0006 nnz(A)) us
//   one change        t(n, w)    = 1.6 (0.3 + 0.012 n + 0.00025 n w + 0.02 m + 0.0006 nnz(A)) us
//   warm-start factor (w^3 - kept^3) / 6 + (w - kept)(w + n) + 2 w^2 per deletion multiply-adds at
//                     0.5 ns (x 1.6), plus two changes (first subproblem, forward substitution)
// (fits to the measured cost, bench/qp_bench.cpp BM_DenseHardTicks and DenseClosedLoop's
// time_over_bound_max_100us, with a 1.6 margin; never fewer than 8 changes; qp_dense_budget.hpp
// keeps the account). iteration_cap() and
// DefaultIterationCap() give the worst case in changes, every one at w = n:
// (1 ms - t0) / t(n, n), e.g. 529 at n = 40 (box), 13 at n = 400 (box); the budget allows more
// changes when W is smaller. QpSettings::max_iterations > 0 overrides it with a plain count.
//
// When the cap is hit: status kMaxIterations, the solution is the current dual iterate's primal
// z clipped to the box (finite; box-feasible; general rows may be violated by
// QpResult::max_violation, which the caller checks). The caller's documented fallback is its own
// (e.g. the shifted previous solution). Non-finite data or breakdown: kNumericalError with z_unc
// or 0 clipped to the box.
//
// Multipliers and the active set are those of the final working set.

#include <Eigen/Dense>

#include <vector>

#include "rigmpc/mpc/qp_cholesky.hpp"
#include "rigmpc/mpc/qp_dense_budget.hpp"
#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc {

/// What the last DenseQpSolver::Solve() did (for benchmarks and logs; the counts are cheap).
struct DenseSolveStats {
  int warm_kept{0};     // working-set rows kept from the previous solve's factor (hot start)
  int warm_appends{0};  // rows appended to reach the warm-start seed
  int warm_removals{0}; // rows removed to reach it
  int appends{0};       // rows appended by the iterations (a violated constraint)
  int removals{0};      // rows removed by the iterations (a wrong-sign multiplier)
  int rebuilds{0};      // factor discarded and rebuilt from scratch
  int dependent{0};     // dual ray steps (a row that depends on the working set)
  int seeded{0};        // rows appended because z_unc violates them (SeedViolated)
  int subproblems{0};   // full steps (back substitution and primal update)
  int batch_rounds{0};  // rounds that appended every violated constraint at once
  int working_set{0};   // final working-set size
  int free_form{0};     // 1 when the solve ended in the free-variable form
  int form_switches{0}; // dual -> free switches (factor of H_FF built)
  int saturated{0};     // 1 when the saturation test gave the solution (every bound active)
};

/// Which factorization the dense solver iterates on (DenseQpOptions::form; tests, bench).
enum class DenseForm { kAuto, kDual, kFree };

/// The dense solver's options beside QpSettings; the defaults are the real-time solver's, the others
/// are for tests and the bench's ablations.
struct DenseQpOptions {
  /// The time budget of one solve for the default (work-bound) iteration cap [us].
  double time_budget_us{1000.0};
  /// kAuto: the form by working-set size; kDual / kFree force one (box QPs only).
  DenseForm form{DenseForm::kAuto};
  /// Seed the working set with the constraints z_unc violates: on a cold start, or always.
  bool seed_violated{true};
  bool seed_always{false};
  /// Rounds that may append every violated constraint at once (0: one per iteration).
  int batch_rounds{100};
};

class DenseQpSolver final : public QpSolver {
 public:
  DenseQpSolver() = default;
  explicit DenseQpSolver(const QpSettings& settings) { settings_ = settings; }

  static constexpr const char* kName = "dense";
  static bool available() noexcept { return true; }
  static int DefaultIterationCap(int n, int m) noexcept;
  static constexpr double kDefaultBudgetUs = DenseQpOptions{}.time_budget_us;

  std::string_view name() const noexcept override { return kName; }
  bool allocation_free() const noexcept override { return true; }

  void Setup(const QpData& qp) override;
  bool UpdateVectors(const Eigen::Ref<const Eigen::VectorXd>& g,
                     const Eigen::Ref<const Eigen::VectorXd>& lb,
                     const Eigen::Ref<const Eigen::VectorXd>& ub,
                     const Eigen::Ref<const Eigen::VectorXd>& lbA,
                     const Eigen::Ref<const Eigen::VectorXd>& ubA) noexcept override;
  void SetWarmStart(std::span<const ActiveSide> active_set) noexcept override;
  void ShiftWarmStart(int stage_vars, int stage_rows) noexcept override;
  void ClearWarmStart() noexcept override { warm_requested_ = false; }
  QpResult Solve() noexcept override;

  int iteration_cap() const noexcept { return budget_.cap(); }
  /// The options from the next Setup (the budget sets the cap there) or Solve on.
  void set_options(const DenseQpOptions& options) noexcept { opt_ = options; }
  const DenseQpOptions& options() const noexcept { return opt_; }
  /// The cost bound the last Solve() charged against the budget [us] (fixed part included).
  double charged_us() const noexcept { return budget_.charged_us(); }
  const DenseSolveStats& last_stats() const noexcept { return stats_; }
  /// The unconstrained minimizer -H^-1 g of the current vectors (the floor of Solve()).
  void SolveUnconstrained(Eigen::Ref<Eigen::VectorXd> z) const noexcept;

 private:
  // Working-set entry kinds: the sign s of its multiplier (s y >= 0), 0 for an equality.
  double RowDot(int k, const Eigen::VectorXd& z) const noexcept;  // c_k' z
  double SchurEntry(int i, int k) const noexcept;                 // c_i' H^-1 c_k
  void ComputePrimal() noexcept;        // z = z_unc - G_W y_W
  // The most violated constraint (-1 if none beyond the tolerance); sets max_violation_.
  int MostViolated(bool skip_working_set, double* violation, std::int8_t* sign) noexcept;
  void ClearWorkingSet() noexcept;
  int FillWarmSigns() noexcept;  // want_ from the warm set; returns how many bounds it holds
  void MoveToWarmSet() noexcept;
  bool TryAppend(int k, std::int8_t sign) noexcept;  // false when the row depends on W
  double SubproblemRhs(int c, std::int8_t sign) const noexcept;  // c' z_unc - b_c
  void SeedViolated() noexcept;
  int CollectViolated(const Eigen::VectorXd& z, int limit) noexcept;  // into list_, the count
  int AppendList(int count) noexcept;  // appends list_[0..count), returns the count
  void RemoveFromWorkingSet(int position) noexcept;
  // The free-variable form (box QPs; qp_dense_free.cpp).
  void set_free_thresholds(double enter, double leave) noexcept {  // kAuto's switch points, fractions of n
    free_enter_ = static_cast<int>(enter * n_);
    free_leave_ = static_cast<int>(leave * n_);
  }
  bool WantsFree(int w) const noexcept;  // whether a working set of w rows should use it
  bool SwitchToFree() noexcept;          // builds the factor of H_FF for the current W
  bool BuildFreeFactor() noexcept;
  void RemoveFromFree(int k) noexcept;   // variable k joins W
  bool AddToFree(int k) noexcept;        // variable k leaves W
  void AppendToWorkingSetList(int k, std::int8_t sign) noexcept;  // W bookkeeping, y_k = 0
  int AppendListFree(int count) noexcept;
  bool MoveToWarmSetFree() noexcept;     // false: the warm set asks for the dual form
  void FreeSubproblem() noexcept;        // y_star_ and the subproblem's primal in tmp_
  bool SolvedSaturated() noexcept;       // the saturation test (QpData::stage_vars)
  // Solve's steps: bounds that cross or a non-finite g end the solve (true); the warm start's
  // factor work charged against the budget; a step toward the subproblem's multipliers (a
  // blocking row removed, or the subproblem solved); several violated rows appended at once (how
  // many); a ray step when row k depends on the working set (false with the status that ends it).
  enum class SubproblemStep { kCapped, kRemoved, kReached };
  bool RejectInputs(QpResult* result) noexcept;
  void ChargeWarmStart() noexcept;
  SubproblemStep StepToSubproblem(int iterations) noexcept;
  int AppendBatch(int iterations) noexcept;
  bool RayStep(int k, std::int8_t sign, QpStatus* failure) noexcept;
  // The iterations from the first violated row k (or the working set's subproblem): kSolved, the
  // cap (kMaxIterations) or the failure that ends them; *iterations counts the changes.
  QpStatus Iterate(int k, std::int8_t sign, bool need_subproblem, int* iterations) noexcept;
  void FinishOutputs(QpStatus status, QpResult* result) noexcept;
  void FallbackOutputs(QpStatus status, QpResult* result) noexcept;

  bool set_up_{false};
  int n_{0}, m_{0};
  Eigen::MatrixXd H_;       // for the objective of a capped iterate
  Eigen::MatrixXd G_;       // n x (n + m): [H^-1, H^-1 A']
  std::vector<int> row_start_;  // CSR of A
  std::vector<int> col_;
  std::vector<double> val_;
  Eigen::VectorXd g_, lo_, hi_;  // lo_, hi_: size n + m, bounds then rows
  Eigen::VectorXd z_unc_, z_, az_, tmp_;

  UpdatableCholesky chol_;
  std::vector<int> w_index_;         // constraint of each working-set position
  std::vector<std::int8_t> w_sign_;  // +1 upper, -1 lower, 0 equality
  std::vector<int> position_;        // working-set position of each constraint, -1 if none
  int w_size_{0};
  Eigen::VectorXd y_, y_star_, column_, row_;  // capacity n
  Eigen::VectorXd u_;  // L^-1 r_W, r_W = C_W z_unc - b_W, kept through appends and removals
  std::vector<double> violation_;        // MostViolated: each constraint's violation (-inf: in W)
  std::vector<int> list_;                // constraints to append
  std::vector<std::int8_t> list_sign_;
  std::vector<double> block_c_, block_s_;  // block append: M(W, new), M(new, new)
  Eigen::VectorXd block_r_;

  std::vector<ActiveSide> warm_;
  std::vector<std::int8_t> want_;  // FillWarmSigns: the sign the warm set asks for, or kNotWanted
  bool warm_requested_{false};
  std::vector<int> out_index_;  // constraints with a nonzero entry in the outputs
  int out_count_{0};
  double max_violation_{0.0};
  DenseSolveStats stats_;
  DenseQpOptions opt_;
  DenseWorkBudget budget_;

  bool free_form_{false};          // W's factor is free_chol_ (H_FF), not chol_ (M_W)
  bool breakdown_{false};          // a non-positive pivot in the free factor
  int free_enter_{0}, free_leave_{0};  // |W| above which the free form takes over / below which a solve starts dual
  UpdatableCholesky free_chol_;
  std::vector<int> f_index_;     // variable of each free position
  std::vector<int> f_position_;  // free position of each variable, -1 in W
  int f_size_{0};
  Eigen::VectorXd rhs_, hz_;
  int stage_vars_{0};  // QpData::stage_vars for a box QP that it divides, else 0
};

}  // namespace rigmpc
