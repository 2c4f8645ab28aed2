#pragma once
// The dead zones of the drives (the report's +-1.04 V for motor 1 and +-1.0 V for motor 2):
// a command u moves the shaft only by its part beyond the dead zone,
//   Effective(u) = sign(u) max(|u| - dz, 0).
// The MPC works in effective commands v and sends Compensate(v) = v + dz tanh(v / smoothing): the
// dead-zone inverse, smoothed near zero so that a command that hovers around zero does not
// chatter between +dz and -dz. The estimator turns the applied commands back into effective ones,
// so that its disturbance estimate carries only the brake and what the linear model misses.

#include <array>
#include <cmath>

#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {

class FrictionModel {
 public:
  FrictionModel() = default;
  FrictionModel(const PlantConfig& plant, double smoothing)
      : dead_zone_{plant.motors[0].dead_zone, plant.motors[1].dead_zone}, smoothing_(smoothing) {}

  /// What reaches the shaft of command u on motor i [V].
  double Effective(int i, double u) const noexcept {
    const double dz = dead_zone(i);
    return u > dz ? u - dz : (u < -dz ? u + dz : 0.0);
  }
  /// The command that makes motor i deliver the effective command v (smoothed inverse) [V].
  double Compensate(int i, double v) const noexcept { return v + dead_zone(i) * std::tanh(v / smoothing_); }
  double dead_zone(int i) const noexcept { return dead_zone_[static_cast<std::size_t>(i)]; }
  double smoothing() const noexcept { return smoothing_; }

 private:
  std::array<double, 2> dead_zone_{};
  double smoothing_{0.05};
};

}  // namespace rigmpc
