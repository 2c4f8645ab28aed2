#include "rigmpc/model/friction.hpp"

#include <cmath>

namespace rigmpc {

StaticInputMap MakeStaticInputMap(const MotorConfig& motor, int direction) {
  const Region region = direction > 0 ? Region::kPositive : Region::kNegative;
  const std::vector<CharacteristicPoint>& points = motor.characteristic(region);
  if (points.size() < 2) return StaticInputMap::DeadZone(motor.dead_zone);
  // Knot 0 where the first two points reach zero speed, then one knot per point: |speed| / A0.
  const double A0 = motor.model(region).A0;
  std::array<double, StaticInputMap::kMaxKnots> a{}, b{};
  std::size_t n = 0;
  a[n] = std::abs(CharacteristicZeroCrossing(points));
  b[n++] = 0.0;
  for (const CharacteristicPoint& p : points) {
    if (n == StaticInputMap::kMaxKnots) break;
    a[n] = std::abs(p.command);
    b[n++] = std::abs(p.speed) / A0;
  }
  return StaticInputMap::FromKnots(a.data(), b.data(), n);
}

std::pair<double, double> EffectiveCommandRange(const MotorConfig& motor, bool friction_feedforward) {
  if (!friction_feedforward) return {motor.command_min, motor.command_max};
  return {-MakeStaticInputMap(motor, -1).Effective(-motor.command_min),
          MakeStaticInputMap(motor, +1).Effective(motor.command_max)};
}

FrictionModel::FrictionModel(const PlantConfig& plant, double smoothing) : smoothing_(smoothing) {
  for (std::size_t i = 0; i < 2; ++i) {
    maps_[i][0] = MakeStaticInputMap(plant.motors[i], +1);
    maps_[i][1] = MakeStaticInputMap(plant.motors[i], -1);
  }
  shaft_friction_ = plant.motors[0].dead_zone;
  shaft_fraction_ = plant.friction_on_shaft ? 1.0 : 0.0;
}

}  // namespace rigmpc
