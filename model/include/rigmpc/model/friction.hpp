#pragma once
// The Coulomb friction of the rig as each motor's command sees it: phi_i(w) = dead_zone_i * s(w),
// with s a smoothed sign, tanh(w / smoothing), so that a compensation does not chatter around zero.
// The estimator subtracts it from the applied commands and the MPC adds it back as a feedforward,
// so that the disturbance estimate carries only the brake and what the linear model misses.

#include <array>
#include <cmath>

#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {

class FrictionModel {
 public:
  FrictionModel() = default;
  FrictionModel(const PlantConfig& plant, double smoothing_speed)
      : dead_zone_{plant.motors[0].dead_zone, plant.motors[1].dead_zone},
        smoothing_(smoothing_speed) {}

  /// The command that motor i spends on friction at speed w [V].
  double Offset(int i, double w) const noexcept {
    return dead_zone_[static_cast<std::size_t>(i)] * std::tanh(w / smoothing_);
  }
  double dead_zone(int i) const noexcept { return dead_zone_[static_cast<std::size_t>(i)]; }

 private:
  std::array<double, 2> dead_zone_{};
  double smoothing_{0.1};
};

}  // namespace rigmpc
