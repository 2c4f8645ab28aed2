#include "rigmpc/mpc/landing_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace rigmpc {

LandingFilter::LandingFilter(double tau, double ts, int horizon)
    : rho_(tau > 0.0 && ts > 0.0 ? std::exp(-ts / tau) : 0.0), out_(static_cast<std::size_t>(std::max(horizon, 1))) {}

std::span<const double> LandingFilter::Shape(std::span<const double> preview) noexcept {
  if (!enabled() || preview.empty()) return preview;
  const std::size_t horizon = out_.size(), n = std::min(preview.size(), horizon);
  // A moving tail (a sine, a ramp) changes at each of its last stages; a step that enters the
  // preview changes only at its last. The QP holds a preview shorter than its horizon at its last
  // value: that tail holds.
  const bool moving = n == horizon && n >= 3 && preview[n - 1] != preview[n - 2] && preview[n - 2] != preview[n - 3];
  if (moving) {
    state_ = preview[0];
    return preview;
  }
  // Last tick's r[k+2] is this tick's r[k+1]: stage j continues from stage j - 1.
  double s = std::isfinite(state_) ? state_ : preview[0];
  for (std::size_t j = 0; j < horizon; ++j) {
    const double r = preview[std::min(j, n - 1)];
    s = r - rho_ * (r - s);
    out_[j] = s;
  }
  state_ = out_[0];
  return std::span<const double>(out_);
}

}  // namespace rigmpc
