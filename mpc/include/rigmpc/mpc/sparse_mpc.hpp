#pragma once
// The sparse (non-condensed) form of the MPC of condensed_mpc.hpp: the same model, cost, targets
// and constraints, with the states as decision variables and the dynamics as equality rows, so
// that H and A are banded and the QP costs O(N) per interior-point iteration (docs/sparse.md).
//
// Decision vector, stage-major, stage j = 0..N-1:   [v1_j, v2_j, x_{j+1}]     (quadratic motor 2)
//                                                    [v1_j, p_j, n_j, x_{j+1}] (L1: v2 = p - n)
// then the soft-limit slack s (when enabled). Rows per stage j:
//   dynamics    x_{j+1} - Ad x_j - Bd1 v1_j - Bd2 v2_j = Bd1 d        (x_0: the measured state)
//   rate        |v_j - v_{j-1}| <= rate Ts, per motor                 (when rate_limit > 0)
//   soft limit  x_{j+1} - s <= ymax,  x_{j+1} + s >= -ymax            (when soft_speed_limit)
// Cost: exactly that of the condensed form (its header), including the small curvature that
// condensed_mpc.cpp puts on the L1 split and the slack (kSplitCurvature times the largest diagonal
// entry of the condensed Hessian), so that both forms have the same minimizer. The QP's objective
// differs from the MPC cost by a constant; cost() adds it back, so the two forms can be compared.
//
// The solver is always SparseQpSolver ("sparse", qp_sparse.hpp); config.backend is not read.
// How it plugs in: SparseMpc has the constructor, Reset() and Solve() of CondensedMpc and returns
// the same MpcStep; MpcController (control/mpc_controller.hpp) runs it when mpc.formulation is
// "sparse". CondensedMpc with backend "sparse" also works (the interior point on the dense
// condensed QP) but gains nothing: the banded structure lives only in this form.
//
// The gain schedule (two regions, hysteresis), the steady-state targets, the fallback (the shifted
// previous plan) and the L1 zeroing of u2 are those of CondensedMpc. The interior point is
// warm-started from the previous tick's iterate shifted by one stage when that tick was solved in
// the same region (SparseQpSolver::ShiftWarmStart), cold after Reset() or a region switch.
//
// Setup (the constructor) builds both regions' QPs and does the solver's symbolic analysis; Solve()
// updates vectors in O(N) and solves: no allocation, no exception.

#include <Eigen/Dense>

#include <array>
#include <span>

#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/condensed_mpc.hpp"
#include "rigmpc/mpc/landing_filter.hpp"
#include "rigmpc/mpc/mpc_config.hpp"
#include "rigmpc/mpc/qp_sparse.hpp"

namespace rigmpc {

class SparseMpc {
 public:
  /// Throws std::invalid_argument for a bad config (horizon < 1, no command range).
  SparseMpc(const PlantConfig& plant, const MpcConfig& config);

  /// Resets the plan and the region (from the speed x0).
  void Reset(double x0) noexcept;
  /// One tick; the arguments of CondensedMpc::Solve. r holds r[k+1 .. k+N].
  const MpcStep& Solve(double x0, double d, std::span<const double> r, const double v_prev[2]) noexcept;

  int horizon() const noexcept { return N_; }
  /// Decision variables per stage (3, or 4 with L1) and rows per stage.
  int stage_vars() const noexcept { return stage_vars_; }
  int stage_rows() const noexcept { return stage_rows_; }
  int variables() const noexcept { return n_; }
  int rows() const noexcept { return m_; }
  Region region() const noexcept { return region_; }
  const MpcConfig& config() const noexcept { return cfg_; }
  /// As CondensedMpc::set_input_range.
  void set_input_range(int i, double lo, double hi) noexcept;

  /// The QP of a region with the vectors of the last tick solved in it.
  const SparseQpData& qp(Region r) const noexcept { return regions_[Index(r)].qp; }
  SparseQpSolver& solver(Region r) noexcept { return regions_[Index(r)].solver; }
  const DiscreteScalarModel& model(Region r) const noexcept { return regions_[Index(r)].model; }
  double terminal_weight(Region r) const noexcept { return regions_[Index(r)].terminal; }
  void SteadyStateTarget(Region reg, double r, double d, double out[2]) const noexcept;

  /// The MPC cost (condensed_mpc.hpp's J, constants included) of the last tick's solution, and of
  /// any decision vector w of this form for the last tick's data.
  double cost() const noexcept { return cost_; }
  double Cost(const Eigen::VectorXd& w) const;
  /// The decision vector of this form for effective commands v (size 2N): the states simulated
  /// from the last tick's x0 and d, v2 split as p = max(v2, 0), n = max(-v2, 0), and the least
  /// slack the states need, max(0, max_j |x_j| - ymax). Cost(LiftCommands(v)) is the MPC cost of
  /// a command plan, whichever form or backend computed it.
  void LiftCommands(const Eigen::VectorXd& v, Eigen::VectorXd& w) const;
  /// The effective commands (size 2N) of a decision vector.
  void DecisionToCommands(const Eigen::VectorXd& w, Eigen::VectorXd& v) const noexcept;
  /// The solver's z, as effective commands, of the last tick (size 2N).
  const Eigen::VectorXd& plan() const noexcept { return plan_v_; }

 private:
  struct RegionQp {
    DiscreteScalarModel model;
    double terminal{};
    SparseQpData qp;
    SparseQpSolver solver;
  };
  static std::size_t Index(Region r) { return static_cast<std::size_t>(r); }
  int V1(int j) const noexcept { return j * stage_vars_; }
  int X(int j) const noexcept { return j * stage_vars_ + stage_vars_ - 1; }  // x_{j+1}
  void BuildRegion(const PlantConfig& plant, Region r, RegionQp& out);
  // The box of every stage's commands (box_) into a QP's bounds.
  void WriteInputBounds(Eigen::VectorXd& lb, Eigen::VectorXd& ub) const noexcept;
  void UseFallback(MpcStep& step) noexcept;

  MpcConfig cfg_;
  LandingFilter landing_;  // the reference the cost tracks
  int N_{}, stage_vars_{}, stage_rows_{}, n_{}, m_{};
  bool has_slack_{}, has_rate_{};
  InputBox box_;
  double speed_limit_{}, ts_{};
  std::array<RegionQp, 2> regions_;
  Region region_{Region::kPositive};
  bool have_plan_{false};
  Region plan_region_{Region::kPositive};

  // Last tick's data (for cost() and LiftCommands()).
  double x0_{}, d_{}, constant_{}, cost_{};
  Region data_region_{Region::kPositive};
  Eigen::VectorXd lbA_, ubA_, targets_, plan_v_;
  MpcStep step_;
};

}  // namespace rigmpc
