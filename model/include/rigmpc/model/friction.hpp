#pragma once
// The drives' static input maps (model/static_input_map.hpp): a command u moves the shaft only by
// its effective part v = Effective(u). By default that is the dead zone (the report's +-1.04 V for
// motor 1 and +-1.0 V for motor 2), Effective(u) = sign(u) max(|u| - dz, 0); with a motor's
// identified static characteristic (plant.motors[i].static_characteristic, per direction) it is the
// Hammerstein inverse of the measured characteristic, so that the linear model's steady state is the
// measured speed at every command of the sweep.
// The MPC works in effective commands v and sends Compensate(v) = v + D(|v|) tanh(v / smoothing),
// D = U - identity the map's offset (dz for the dead zone): the inverse, smoothed near zero so that a
// command that hovers around zero does not chatter between +D and -D. Away from the smoothing band
// Effective(Compensate(v)) = v. The estimator turns the applied commands back into effective ones,
// so that its disturbance estimate carries only the brake and what the linear model misses.

#include <array>
#include <cmath>
#include <tuple>    // std::tie of EffectiveCommandRange in the MPC forms
#include <utility>

#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/static_input_map.hpp"

namespace rigmpc {

/// The map of one motor in one direction (+1: u > 0, -1: u < 0): the identified static
/// characteristic when the config has one, else the dead zone.
StaticInputMap MakeStaticInputMap(const MotorConfig& motor, int direction);

/// The effective command range [Effective(command_min), Effective(command_max)] of motor i, the
/// MPC's input bounds; [command_min, command_max] when the feedforward is off.
std::pair<double, double> EffectiveCommandRange(const MotorConfig& motor, bool friction_feedforward);

class FrictionModel {
 public:
  FrictionModel() = default;
  FrictionModel(const PlantConfig& plant, double smoothing);

  /// What reaches the shaft of command u on motor i [V].
  double Effective(int i, double u) const noexcept {
    const StaticInputMap& m = map(i, u);
    return std::copysign(m.Effective(std::abs(u)), u) + 0.0;
  }
  /// The command that makes motor i deliver the effective command v (smoothed inverse) [V].
  double Compensate(int i, double v) const noexcept {
    return v + map(i, v).Offset(std::abs(v)) * std::tanh(v / smoothing_);
  }
  /// The dead zone in the direction of u (the plain dead zone, or where the map reaches zero) [V].
  double dead_zone(int i, double u = 1.0) const noexcept { return map(i, u).dead_zone(); }
  double smoothing() const noexcept { return smoothing_; }

 private:
  const StaticInputMap& map(int i, double u) const noexcept {
    return maps_[static_cast<std::size_t>(i)][u < 0 ? 1 : 0];
  }

  std::array<std::array<StaticInputMap, 2>, 2> maps_{};  // [motor][positive, negative]
  double smoothing_{0.05};
};

}  // namespace rigmpc
