#pragma once
// The condensed linear MPC of the rig (the README, "The MPC"; docs/mpc_tradeoffs.md).
//
// Model, per region of the gain schedule, in effective commands v (after the dead zones, see
// model/friction.hpp) and the input disturbance d (motor-1 command volts, from the estimator):
//   x[i+1] = Ad x[i] + Bd1 (v1[i] + d) + Bd2 v2[i],   y = x.
// Over N stages, X = Phi x0 + Cd d + Gamma V. The cost
//   sum_{i=1..N} q_i (x_i - r_i)^2 + sum_{i=0..N-1} (v_i - vs_i)' R (v_i - vs_i)
//     + sum_{i=0..N-1} (v_i - v_{i-1})' S (v_i - v_{i-1})              (v_{-1}: applied last tick)
// with q_N = P, the Riccati solution of (Ad, Bd, q, R), as the terminal weight, and vs_i the
// steady-state target for r_{i+1} (offset-free: it uses d; motor 2 at its least, taking only what
// motor 1 at its limit cannot hold). Constraints: the command box; optional rate limits
// |v_i - v_{i-1}| <= rate Ts as general rows; optional soft speed limits |x_i| <= ymax + s with
// one slack s >= 0 under an exact (linear) penalty. With mpc.landing_time_constant the r_i of the
// cost are the preview's landing filtered (landing_filter.hpp); the hedge's rows read the preview.
//
// Motor 2 (R5): quadratic penalty by default; with the L1 option the decision variables per stage
// are [v1, p, n] with v2 = p - n, p, n >= 0 and a linear weight on p + n, so the QP stays a QP and
// v2 is exactly zero unless its marginal value exceeds the weight.
//
// The delay hedge (mpc.delay_hedge_margin > 0, while the caller passes set_late_start): a plant one
// tick slower than the delay predicted through reaches x'_1 over stage 0 (the estimate after the
// commands written delay + 1 .. 1 ticks ago: the caller's) and then applies the plan a stage late,
// x'_{i+1} = Ad x'_i + Bd1 (v1[i-1] + d) + Bd2 v2[i-1]. Soft rows keep x'_2 .. x'_N within the
// margin of r on the side the plan approaches r from (r_i >= x0: x'_{i+1} <= r_i + margin, else
// x'_{i+1} >= r_i - margin), with their own slack under soft_limit_penalty. A plan that lands that
// plant without overshoot lands the plant it predicts as well, a tick or two later. Where x'_1
// (which no decision moves) is past the margin already, the rows hold it where it is (their bound
// moves to x'_1): the plan pushes it no further.
//
// Setup (the constructor) builds both regions' QPs and solvers (and their hedged QPs); Solve() only updates vectors
// (O(N) for the linear term, by a backward recursion) and calls the solver: no allocation, no
// exception.

#include <Eigen/Dense>

#include <array>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/form_common.hpp"
#include "rigmpc/mpc/landing_filter.hpp"
#include "rigmpc/mpc/mpc_config.hpp"
#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc {

struct MpcStep {
  double v[2]{};          // effective commands to apply now
  double target[2]{};     // steady-state target of the first stage
  QpResult qp;
  Region region{Region::kPositive};
  bool fallback{false};   // the QP failed and the shifted previous plan was used
  double predicted_next{};// x[1] of the plan
};

class CondensedMpc {
 public:
  /// Throws std::invalid_argument for a bad config (unknown backend, bad weights).
  CondensedMpc(const PlantConfig& plant, const MpcConfig& config);

  /// Resets the plan, the warm start and the region (from the speed x0).
  void Reset(double x0) noexcept;
  /// One tick. r holds r[k+1 .. k+N] (size N); v_prev the effective commands applied last tick.
  const MpcStep& Solve(double x0, double d, std::span<const double> r, const double v_prev[2]) noexcept;

  int horizon() const noexcept { return N_; }
  int stage_vars() const noexcept { return stage_vars_; }
  int variables() const noexcept { return n_; }
  Region region() const noexcept { return region_; }
  const MpcConfig& config() const noexcept { return cfg_; }
  /// The effective-command box [lo, hi] of motor i.
  double v_min(int i) const noexcept { return box_.lo[static_cast<std::size_t>(i)]; }
  double v_max(int i) const noexcept { return box_.hi[static_cast<std::size_t>(i)]; }
  /// Moves motor i's box to [lo, hi] (lo < 0 < hi) from the next Solve on: the friction model's
  /// range at its current shaft fraction.
  void set_input_range(int i, double lo, double hi) noexcept;
  /// The late plant's speed x'_1 for the next Solve only (above), or NaN: no hedge. Ignored with
  /// mpc.delay_hedge_margin 0.
  void set_late_start(double x_late) noexcept { x_late_ = x_late; }
  /// The last plan's effective commands, [v1, v2] per stage (size 2N).
  const Eigen::VectorXd& plan() const noexcept { return plan_v_; }
  /// Whether the last Solve kept the late plant's rows (the hedge was on and not lost).
  bool hedged() const noexcept { return hedged_; }
  /// The hedged QP of a region (n + 1 variables: the hedge's slack last; m + 2 (N - 1) rows) with
  /// the vectors of the last hedged tick solved in it, or the plain one with the hedge off.
  const QpData& hedged_qp(Region r) const noexcept;

  /// The QP of a region with the vectors of the last tick solved in it (for tests, benchmarks and
  /// --export-qp: H and A are fixed, g, lb, ub, lbA, ubA change each tick).
  const QpData& qp(Region r) const noexcept { return regions_[Index(r)].qp; }
  QpSolver& solver(Region r) noexcept { return *regions_[Index(r)].solver; }
  const QpSolver& solver(Region r) const noexcept { return *regions_[Index(r)].solver; }
  /// The effective commands v (size 2N) of a decision vector z.
  void DecisionToCommands(const Eigen::VectorXd& z, Eigen::VectorXd& v) const noexcept;
  const DiscreteScalarModel& model(Region r) const noexcept { return regions_[Index(r)].model; }
  double terminal_weight(Region r) const noexcept { return regions_[Index(r)].terminal; }

  /// The steady-state effective commands that hold speed r against d in region `reg`, motor 2 at its
  /// least (exposed for tests).
  void SteadyStateTarget(Region reg, double r, double d, double out[2]) const noexcept;

 private:
  struct RegionQp {
    DiscreteScalarModel model;
    double terminal{};            // q_N
    Eigen::VectorXd qx;           // stage weights q_1..q_N
    Eigen::VectorXd phi;          // phi(i) = Ad^(i+1)
    Eigen::VectorXd cd;           // cd(i) = Bd1 sum_{k<=i} Ad^k
    Eigen::VectorXd g_x0, g_d;    // v-space linear-term coefficients of x0 and d
    QpData qp;                    // decision space
    std::unique_ptr<QpSolver> solver;
    QpData hedge_qp;              // qp with the late plant's rows and their slack (its vectors: the hedged tick's)
    std::unique_ptr<QpSolver> hedge_solver;
  };
  static std::size_t Index(Region r) { return static_cast<std::size_t>(r); }

  void BuildRegion(const PlantConfig& plant, Region r, RegionQp& out);
  void BuildHedge(const Eigen::MatrixXd& gammaT, double slack_curvature, RegionQp& out);
  // The hedge rows' bounds for this tick into reg's hedged QP; false when the hedge is lost.
  bool WriteHedgeRows(RegionQp& reg, double x0, double d, std::span<const double> r) noexcept;
  // The box of every stage's commands (box_) into a QP's bounds.
  void WriteInputBounds(Eigen::VectorXd& lb, Eigen::VectorXd& ub) const noexcept;
  void BuildWarmStart(const RegionQp& from, bool from_hedged, Region to) noexcept;
  void UseFallback(MpcStep& step) noexcept;

  MpcConfig cfg_;
  LandingFilter landing_;  // the reference the cost tracks (the hedge reads the preview itself)
  int N_{};
  int stage_vars_{};   // 2 (quadratic) or 3 (L1)
  int stage_rows_{};   // general rows per stage
  int n_{};            // decision variables (N stage_vars + slack)
  int m_{};            // general rows
  bool has_slack_{};
  InputBox box_;
  double speed_limit_{};
  double ts_{};
  std::array<RegionQp, 2> regions_;
  bool hedge_{false};                        // delay_hedge_margin > 0: hedged QPs are built
  double x_late_{std::numeric_limits<double>::quiet_NaN()};
  bool hedged_{false};
  bool plan_hedged_{false};
  Region region_{Region::kPositive};
  bool have_plan_{false};
  Region plan_region_{Region::kPositive};

  // Per-tick workspaces, sized at setup.
  Eigen::VectorXd g_v_, g_, lb_, ub_, lbA_, ubA_, rho_, targets_, plan_v_, v_work_;
  std::vector<ActiveSide> warm_, hedge_warm_;
  MpcStep step_;
};

}  // namespace rigmpc
