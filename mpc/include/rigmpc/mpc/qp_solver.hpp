#pragma once
// The solver interface shared by every QP backend (see qp_problem.hpp for the problem and the
// sign conventions). Real-time shape: Setup() once (may allocate, may throw), then per tick
// UpdateVectors() and Solve(), both noexcept; backends whose Solve() does not allocate say so in
// allocation_free().

#include <Eigen/Dense>

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rigmpc/mpc/qp_problem.hpp"

namespace rigmpc {

struct QpSettings {
  /// Iteration cap of an active-set backend; 0 picks DenseQpSolver::DefaultIterationCap(n, m).
  /// The interior-point backend uses it as its own cap when > 0 (default 3000).
  int max_iterations{0};
  /// Absolute primal feasibility tolerance (a constraint counts as violated above it).
  double primal_tolerance{1e-9};
  /// Interior-point convergence tolerance (Ipopt's tol).
  double ipopt_tolerance{1e-10};
};

struct QpResult {
  QpStatus status{QpStatus::kNotSetUp};
  int iterations{0};        // active-set changes (dense) or interior-point iterations (ipopt)
  double objective{0.0};    // 0.5 z'Hz + g'z at the returned solution
  double max_violation{0.0};  // largest constraint violation of the returned solution
  int active_constraints{0};  // size of the final working set (dense), active count (others)
};

class QpSolver {
 public:
  virtual ~QpSolver() = default;

  virtual std::string_view name() const noexcept = 0;
  /// True when Solve() never allocates (a real-time backend).
  virtual bool allocation_free() const noexcept = 0;

  /// Validates (ValidateQpData; throws std::invalid_argument), stores H, A and the vectors, sizes
  /// every buffer. May be called again to change the problem.
  virtual void Setup(const QpData& qp) = 0;

  /// New vectors for the fixed H and A. Returns false (and changes nothing) on a size mismatch.
  virtual bool UpdateVectors(const Eigen::Ref<const Eigen::VectorXd>& g,
                             const Eigen::Ref<const Eigen::VectorXd>& lb,
                             const Eigen::Ref<const Eigen::VectorXd>& ub,
                             const Eigen::Ref<const Eigen::VectorXd>& lbA,
                             const Eigen::Ref<const Eigen::VectorXd>& ubA) noexcept = 0;

  /// Warm start for the next Solve() only: an active set (size n + m, see qp_problem.hpp for the
  /// numbering). Ignored by backends that cannot use it; a wrong size clears the warm start.
  virtual void SetWarmStart(std::span<const ActiveSide> active_set) noexcept { (void)active_set; }
  /// Warm start for the next Solve() from the last solution's active set, shifted by one stage of
  /// a stage-major layout (ShiftActiveSet). ShiftWarmStart(0, 0) reuses it unshifted.
  /// For another layout, build the set from active_set() and call SetWarmStart().
  virtual void ShiftWarmStart(int stage_vars, int stage_rows) noexcept {
    (void)stage_vars;
    (void)stage_rows;
  }
  /// The next Solve() starts cold (the default after each Solve()).
  virtual void ClearWarmStart() noexcept {}

  virtual QpResult Solve() noexcept = 0;

  const QpDims& dims() const noexcept { return dims_; }
  /// Sized at Setup; valid after Solve() (the safe fallback on a failed solve).
  const Eigen::VectorXd& solution() const noexcept { return solution_; }
  /// Size n + m, sign convention of qp_problem.hpp.
  const Eigen::VectorXd& multipliers() const noexcept { return multipliers_; }
  /// Active set of the last solution (size n + m).
  std::span<const ActiveSide> active_set() const noexcept { return active_set_; }

  const QpSettings& settings() const noexcept { return settings_; }
  /// Takes effect at the next Setup().
  void set_settings(const QpSettings& settings) { settings_ = settings; }

 protected:
  /// Sizes the common outputs (called by backends in Setup()).
  void ResizeOutputs(const QpDims& dims);

  QpSettings settings_;
  QpDims dims_;
  Eigen::VectorXd solution_;
  Eigen::VectorXd multipliers_;
  std::vector<ActiveSide> active_set_;
};

/// The warm start of a stage-major MPC from the last active set `old` (n bounds, then rows): entry
/// k takes old entry k + stage_vars (rows: k + stage_rows), the last stage repeats the old last
/// stage, bounds past the last whole stage (a slack) keep their own; a stage size of 0 copies.
/// `out` has old's size.
void ShiftActiveSet(std::span<const ActiveSide> old, int n, int stage_vars, int stage_rows,
                    std::span<ActiveSide> out) noexcept;

/// The backend names this build knows ("dense", "ipopt", ...), available or not.
std::vector<std::string> QpBackendNames();
/// Whether the named backend is compiled in and usable.
bool QpBackendAvailable(std::string_view name);
/// Throws std::invalid_argument naming the known backends for an unknown or unavailable name.
std::unique_ptr<QpSolver> MakeQpSolver(std::string_view name, const QpSettings& settings = {});

}  // namespace rigmpc
