#pragma once
// One drive's identified static input map in one direction, in magnitudes: the effective command
// b = V(a) that a command of magnitude a delivers to the linear model, and its inverse a = U(b).
// V is piecewise linear through knots (a_k, b_k), b_0 = 0 at a_0 (the dead zone), strictly
// increasing; beyond the last knot it goes on with the slope of the last segment (the drive's
// incremental gain where the sweep still sees it: past the last unsaturated point the speed
// saturates, and the drive goes on pushing as it did). A single knot (dz, 0) is the plain dead zone:
// V(a) = a - dz, U(b) = b + dz (slope 1).
//
// The knots come from the static characteristic (figure 1.1, rigmpc identify --experiment static):
// b_k = speed_k / A0 with A0 the gain of the direction's model, so that the linear model's steady
// state A0 * V(a) is the measured speed at every point of the sweep (a Hammerstein inverse).

#include <array>
#include <cstddef>

namespace rigmpc {

class StaticInputMap {
 public:
  static constexpr std::size_t kMaxKnots = 33;  // the zero knot and up to 32 measured points

  /// The plain dead zone dz >= 0.
  static StaticInputMap DeadZone(double dz) noexcept {
    StaticInputMap m;
    m.a_[0] = dz;
    m.n_ = 1;
    return m;
  }
  /// Knots by increasing a and b, b[0] == 0; the caller validates (plant_config.cpp). At most
  /// kMaxKnots are used.
  static StaticInputMap FromKnots(const double* a, const double* b, std::size_t n) noexcept {
    StaticInputMap m;
    m.n_ = n < kMaxKnots ? n : kMaxKnots;
    for (std::size_t k = 0; k < m.n_; ++k) {
      m.a_[k] = a[k];
      m.b_[k] = b[k];
    }
    const std::size_t l = m.n_ - 1;
    if (l > 0) m.slope_ = (m.b_[l] - m.b_[l - 1]) / (m.a_[l] - m.a_[l - 1]);
    return m;
  }

  /// V(a): the effective command of a command of magnitude a >= 0 (0 inside the dead zone).
  double Effective(double a) const noexcept {
    if (a <= a_[0]) return 0.0;
    const std::size_t last = n_ - 1;
    if (a >= a_[last]) return b_[last] + (a - a_[last]) * slope_;
    std::size_t k = 0;
    while (a > a_[k + 1]) ++k;
    return b_[k] + (a - a_[k]) * (b_[k + 1] - b_[k]) / (a_[k + 1] - a_[k]);
  }
  /// A(b) - b / ratio, where A(b) is the magnitude a >= 0 at which the blend g(a) = drive V(a) +
  /// shaft a delivers b >= 0 (drive: the friction model's drive share times a braking ratio; shaft:
  /// its shaft fraction): g runs through the same knots and is strictly increasing once shaft > 0;
  /// with shaft = 0, A(0) is the dead zone. Written per segment as a0 - g0 s + b (s - 1 / ratio),
  /// so that a plain dead zone gives its dz exactly.
  double BlendedOffset(double b, double drive, double shaft, double ratio) const noexcept {
    if (b <= shaft * a_[0]) return shaft > 0.0 ? b * (1.0 / shaft - 1.0 / ratio) : a_[0] - b / ratio;
    double a0 = a_[0], g0 = shaft * a_[0];
    for (std::size_t k = 1; k < n_; ++k) {
      const double g1 = drive * b_[k] + shaft * a_[k];
      if (b <= g1) {
        const double s = (a_[k] - a0) / (g1 - g0);
        return a0 - g0 * s + b * (s - 1.0 / ratio);
      }
      a0 = a_[k];
      g0 = g1;
    }
    const double s = 1.0 / (drive * slope_ + shaft);
    return a0 - g0 * s + b * (s - 1.0 / ratio);
  }
  double dead_zone() const noexcept { return a_[0]; }
  /// dV/da beyond the last knot (1 for a plain dead zone).
  double slope() const noexcept { return slope_; }
  std::size_t knots() const noexcept { return n_; }

 private:
  std::array<double, kMaxKnots> a_{};
  std::array<double, kMaxKnots> b_{};
  std::size_t n_{1};
  double slope_{1.0};  // dV/da beyond the last knot
};

}  // namespace rigmpc
