#include "rigmpc/mpc/landing_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace rigmpc {

LandingFilter::LandingFilter(double tau, double ts, int horizon)
    : rho_(tau > 0.0 && ts > 0.0 ? std::exp(-ts / tau) : 0.0), out_(static_cast<std::size_t>(std::max(horizon, 1))) {}

std::span<const double> LandingFilter::Shape(std::span<const double> preview) noexcept {
  const std::size_t n = std::min(preview.size(), out_.size());
  const double target = n > 0 ? preview[n - 1] : 0.0;
  const bool landing = enabled() && n >= 2 && preview[n - 2] == target;
  if (!landing) {
    state_ = n > 0 ? preview[0] : state_;
    return preview;
  }
  // The landing's first stage: from there to the horizon's end the preview holds the target.
  std::size_t held = n - 1;
  while (held > 0 && preview[held - 1] == target) --held;
  // Last tick's r[k+2] is this tick's r[k+1]: stage j continues from stage j - 1 of this tick.
  double s = std::isfinite(state_) ? state_ : preview[0];
  for (std::size_t j = 0; j < n; ++j) {
    s = j >= held ? target - rho_ * (target - s) : preview[j];
    out_[j] = s;
  }
  state_ = out_[0];
  return std::span<const double>(out_.data(), n);
}

}  // namespace rigmpc
