#pragma once
// The landing filter (mpc.landing_time_constant): a first-order prefilter on the reference's steps,
// for both MPC forms. Unless the preview's tail moves (each of its last three stages differs from
// the next: a sine, a ramp; a preview shorter than the horizon, which the QP holds at its last
// value, does not), the reference the QP tracks is the preview passed through a first-order filter, stage by stage,
// from last tick's filtered value: each stage closes the share 1 - rho = 1 - exp(-Ts / tau) of its
// gap to the preview's value there. Each instant keeps its filtered value as it moves up the
// preview, so a step that enters the preview while the last one is still being approached
// continues from where that approach is. Elsewhere (a sine, any moving tail) it is the preview
// itself, and the filter restarts from its first value. A converged hold stays the hold.
//
// Why: the MPC lands near time-optimally on its model, so a plant whose push is e stronger lands
// past the reference by e of the last ticks' moves, and each tick of command delay it predicts
// through adds its moves to that (the prediction runs the commands in flight through the model).
// A reference that closes 1 - rho of its gap per tick bounds those moves near the reference. A
// disturbance is rejected at full speed: the filter reshapes the reference, not the feedback.
//
// One Shape() per tick, with the preview advancing a tick: where the caller shifts the preview by
// more (a change of the delay it predicts through), the approach runs a tick ahead or behind.
// Shape() writes into a buffer sized at construction: no allocation, no exception.

#include <limits>
#include <span>
#include <vector>

namespace rigmpc {

class LandingFilter {
 public:
  /// tau [s] (0: off), the tick ts [s] and the horizon N (the stages the QP reads).
  LandingFilter(double tau, double ts, int horizon);

  bool enabled() const noexcept { return rho_ > 0.0; }
  double rho() const noexcept { return rho_; }
  /// Restarts the filter at the speed x0: a step already in the preview is approached from there.
  void Reset(double x0) noexcept { state_ = x0; }
  /// The reference r[k+1 .. k+N] the QP tracks: N filtered stages (the filter's buffer; a shorter
  /// preview is held at its last value), or `preview` itself where its tail moves or the filter is
  /// off. Called once per tick: the state advances by one tick.
  std::span<const double> Shape(std::span<const double> preview) noexcept;

 private:
  double rho_{0.0};
  double state_{std::numeric_limits<double>::quiet_NaN()};  // last tick's filtered r[k+1]
  std::vector<double> out_;
};

}  // namespace rigmpc
