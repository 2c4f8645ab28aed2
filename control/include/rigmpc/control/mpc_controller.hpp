#pragma once
// The MPC behind the controller interface: the MPC of mpc/ on the estimate, with the friction
// feedforward outside the QP (model/friction.hpp). The form follows mpc.formulation: "sparse" runs
// SparseMpc (states as variables, banded KKT, SuiteSparse interior point: O(N) per iteration),
// "condensed" CondensedMpc on the QP backend mpc.backend (dense by default; sparse and ipopt too).
//
// QP outcomes: solved -> its first move; iteration cap -> the solver's best box-feasible iterate
// (status kIterationCap); infeasible or numerical failure -> the previous plan shifted by one
// stage (status kFallback). A non-finite command is never produced.
//
// A stated command delay (plant.command_delay_ticks = D) is predicted through, as MATLAB's MPC does
// by augmenting the model with the delay: the QP starts from the speed the estimate reaches once the
// D commands already written have been applied (the model of the speed's sign at each step, with
// the disturbance estimate), and reads the preview D ticks further on. D is the stated delay plus
// the estimator's learnt error of it (ControlInput::command_delay) rounded, with a hysteresis
// of kDelayHysteresis ticks so that an estimate near a half tick does not switch it every tick.
//
// The delay hedge (mpc.delay_hedge_margin, condensed_mpc.hpp): while a delay a tick longer than D
// is within kHedgeSigmas std of the estimator's learnt one, the QP is told the speed such a plant
// reaches over its stage 0 (under the commands written D + 1 .. 1 ticks ago), and keeps that plant
// from landing past the reference.
//
// Motor 1's dead-zone inverse keeps its side until v1 passes mpc.friction_uncertainty of the dead
// zone the other way (model/friction.hpp, mpc_config.hpp):
// the two sides' smoothed inverses, each shifted by that band, meet where the side changes, so the
// command is continuous and the jump of twice the dead zone never happens near a steady state.

#include <array>
#include <memory>
#include <span>
#include <variant>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/model/friction.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/condensed_mpc.hpp"
#include "rigmpc/mpc/sparse_mpc.hpp"

namespace rigmpc {

/// One of the two MPC forms behind their common calls (same constructor arguments, Reset, Solve,
/// MpcStep): SparseMpc for config.formulation kSparse, CondensedMpc otherwise. Solve and Reset
/// dispatch through std::visit: no allocation, no exception.
class MpcForm {
 public:
  /// Throws std::invalid_argument for a bad config (the form's constructor).
  MpcForm(const PlantConfig& plant, const MpcConfig& config);

  void Reset(double x0) noexcept;
  const MpcStep& Solve(double x0, double d, std::span<const double> r, const double v_prev[2]) noexcept;
  int horizon() const noexcept;
  const MpcConfig& config() const noexcept;
  /// Motor i's effective-command box from the next Solve on (lo < 0 < hi).
  void set_input_range(int i, double lo, double hi) noexcept;

  bool is_sparse() const noexcept { return std::holds_alternative<SparseMpc>(form_); }
  /// The condensed form (nullptr when sparse) and the sparse form (nullptr when condensed).
  const CondensedMpc* condensed() const noexcept { return std::get_if<CondensedMpc>(&form_); }
  CondensedMpc* condensed() noexcept { return std::get_if<CondensedMpc>(&form_); }
  const SparseMpc* sparse() const noexcept { return std::get_if<SparseMpc>(&form_); }
  SparseMpc* sparse() noexcept { return std::get_if<SparseMpc>(&form_); }

 private:
  std::variant<CondensedMpc, SparseMpc> form_;
};

class MpcController final : public Controller {
 public:
  MpcController(const PlantConfig& plant, const MpcConfig& config);

  std::string_view name() const noexcept override { return "mpc"; }
  int preview_length() const noexcept override { return mpc_.horizon() + delay_ + kMaxUnstatedDelayTicks; }
  bool uses_friction_model() const noexcept override { return mpc_.config().friction_feedforward; }
  void Reset(double y0) noexcept override;
  ControlOutput Compute(const ControlInput& in) noexcept override;

  const MpcForm& mpc() const noexcept { return mpc_; }
  MpcForm& mpc() noexcept { return mpc_; }
  const MpcStep& last_step() const noexcept { return *last_step_; }
  /// The effective commands of the last tick (the next Solve's v_prev; zero after Reset).
  const double* v_prev() const noexcept { return last_v_; }
  /// The speed the estimate y_hat reaches after the commands in flight, with disturbance d.
  double PredictThroughDelay(double y_hat, double d) const noexcept;
  /// The speed y_hat reaches under the commands written `oldest` .. `newest` ticks ago (oldest first).
  double PredictThrough(int oldest, int newest, double y_hat, double d) const noexcept;
  /// The command delay predicted through [ticks]: the stated one and the learnt one, rounded.
  int delay() const noexcept { return delay_; }

  static constexpr double kDelayHysteresis = 0.1;  // [ticks] past the half tick before D changes
  static constexpr double kHedgeSigmas = 3.0;      // a delay this many std from the learnt one is implausible

 private:
  // The friction model at shaft fraction f and size k (NaN: keep), and the QP's box with them.
  void ApplyFriction(double f, double k) noexcept;
  // The speed whose sign the shaft's friction opposes.
  static double Motion(double w, const ControlInput& in, std::span<const double> preview) noexcept;
  // The late plant's start for the delay hedge, or NaN while a tick more delay is implausible.
  double LateStart(const ControlInput& in, double d) const noexcept;
  // The delay predicted through from the estimate of the whole delay (stated + learnt).
  void FollowDelay(double estimate) noexcept;
  // The effective command written `ago` ticks before this one (1: the last tick's).
  const std::array<double, 2>& Written(int ago) const noexcept;

  MpcForm mpc_;
  FrictionModel friction_;
  ControlLimits limits_;
  double last_v_[2]{};
  const MpcStep* last_step_{nullptr};
  int stated_delay_{0};         // plant.command_delay_ticks
  int delay_{0};                // predicted through: 0 .. stated_delay_ + kMaxUnstatedDelayTicks
  double friction_side_{1.0};   // the side of motor 1's inverse (+1 / -1), with hysteresis
  std::array<DiscreteScalarModel, 2> models_{};   // per region, for the prediction through the delay
  static constexpr int kHistory = kMaxCommandDelayTicks + kMaxUnstatedDelayTicks + 1;  // and the hedge's tick
  std::array<std::array<double, 2>, kHistory> written_{};  // effective commands, ring
  int written_head_{0};                                    // the slot of the newest
};

}  // namespace rigmpc
