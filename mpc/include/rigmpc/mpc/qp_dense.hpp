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
// (dependent rows are skipped; rebuilt when most of it goes), so an unchanged set costs no
// factorization. The iteration starts from y = 0, which is dual feasible for any W. A good seed
// makes the number of iterations the number of active-set changes between ticks. Without a warm
// start call before Solve(), the solve is cold.
//
// Iteration cap and time budget: active-set methods have no useful polynomial worst-case bound
// (Klee-Minty-like sequences exist), so the cap comes from a time budget: 1 ms of the 5 ms tick
// for the QP. One iteration (an append or a removal, the subproblem solve, the primal update and
// the violation scan) costs O(n |W| + |W|^2 + nnz(A)); measured with bench/qp_bench.cpp
// (BM_DenseIteration, cold solves of the constrained ticks, AMD EPYC 2 cores, -O3 -march=native,
// machine shared, load ~15) at 0.91 / 1.6 / 2.5 / 4.9 us per iteration for n = 40 / 100 / 200 /
// 400 with box constraints (|W| <= 44), and 4.2 / 15 / 49 / 169 us for n = 60 / 150 / 300 / 600
// with rate rows and soft limits (|W| up to 60 / 122 / 222 / 427). The fit
//   t(n, w) = 0.5 us + 0.011 us * n + 0.0008 us * w^2
// matches both within 20 %. DefaultIterationCap(n, m) = clamp(1 ms / t(n, n/2), 8, 20000):
// 793 iterations at n = 40, 212 at n = 120, 27 at n = 400, 12 at n = 600. Warm-started from the
// shifted previous active set the bench sequences need 0.1 (box) to 0.75 (rows) iterations per
// tick on average, so the cap only binds on large transients at large n; QpSettings::max_iterations
// overrides it.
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
#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc {

class DenseQpSolver final : public QpSolver {
 public:
  DenseQpSolver() = default;
  explicit DenseQpSolver(const QpSettings& settings) { settings_ = settings; }

  static constexpr const char* kName = "dense";
  static bool available() noexcept { return true; }
  static int DefaultIterationCap(int n, int m) noexcept;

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

  int iteration_cap() const noexcept { return cap_; }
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
  std::int8_t WarmSign(int c) const noexcept;  // working-set sign the warm set asks for
  void MoveToWarmSet() noexcept;
  bool TryAppend(int k, std::int8_t sign) noexcept;  // false when the row depends on W
  void RemoveFromWorkingSet(int position) noexcept;
  void FinishOutputs(QpStatus status, QpResult* result) noexcept;
  void FallbackOutputs(QpStatus status, QpResult* result) noexcept;

  bool set_up_{false};
  int n_{0}, m_{0}, cap_{0};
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

  std::vector<ActiveSide> warm_;
  bool warm_requested_{false};
  std::vector<int> out_index_;  // constraints with a nonzero entry in the outputs
  int out_count_{0};
  double max_violation_{0.0};
};

}  // namespace rigmpc
