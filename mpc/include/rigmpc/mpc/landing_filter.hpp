#pragma once
// The landing filter (mpc.landing_time_constant): a first-order prefilter on the reference's steps,
// for both MPC forms. Where the preview's tail holds its last value (a landing: a step in view or
// a hold), the reference the QP tracks closes the share 1 - rho = 1 - exp(-Ts / tau) of its gap
// to that value per tick, from where last tick's filtered reference was; elsewhere (a sine, any
// moving tail) it is the preview itself. A hold stays a hold: the filter only reshapes a step.
//
// Why: the MPC lands near time-optimally on its model, so a plant whose push is e stronger lands
// past the reference by e of the last ticks' moves, and each tick of command delay it predicts
// through adds its moves to that (the prediction runs the commands in flight through the model).
// A reference that closes 1 - rho of its gap per tick bounds those moves near the reference. A
// disturbance is rejected at full speed: the filter reshapes the reference, not the feedback.
//
// Shape() writes into a buffer sized at construction: no allocation, no exception.

#include <limits>
#include <span>
#include <vector>

namespace rigmpc {

class LandingFilter {
 public:
  /// tau [s] (0: off), the tick ts [s] and the longest preview Shape() is given.
  LandingFilter(double tau, double ts, int horizon);

  bool enabled() const noexcept { return rho_ > 0.0; }
  double rho() const noexcept { return rho_; }
  /// Forgets the filter's state: the next Shape() starts from its preview's first value.
  void Reset() noexcept { state_ = std::numeric_limits<double>::quiet_NaN(); }
  /// The filtered preview r[k+1 ..] (a view of the filter's buffer, or `preview` itself when off or
  /// with no landing in view). Called once per tick: the state advances by one tick.
  std::span<const double> Shape(std::span<const double> preview) noexcept;

 private:
  double rho_{0.0};
  double state_{std::numeric_limits<double>::quiet_NaN()};  // last tick's filtered r[k+1]
  std::vector<double> out_;
};

}  // namespace rigmpc
