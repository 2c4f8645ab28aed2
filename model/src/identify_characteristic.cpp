#include "rigmpc/model/identify_characteristic.hpp"

#include <cmath>

namespace rigmpc {

std::vector<CharacteristicPoint> SelectCharacteristic(const StaticCharacteristic& sc, int direction,
                                                      const CharacteristicSelection& selection) {
  const double saturation = direction > 0 ? sc.max_speed : -sc.min_speed;
  const double top = selection.saturation_fraction * saturation;
  std::vector<CharacteristicPoint> points;
  // sc.points run by increasing command: walk away from zero in the requested direction.
  const auto take = [&](const StaticPoint& p) {
    const double u = direction * p.command;
    const double y = direction * p.speed_from_motion;
    if (!(u > 0) || !std::isfinite(y) || y < selection.min_speed || y > top) return;
    if (!points.empty() && !(y > direction * points.back().speed)) return;  // keep |speed| increasing
    if (points.size() < kMaxCharacteristicPoints) points.push_back({p.command, p.speed_from_motion});
  };
  if (direction > 0)
    for (auto it = sc.points.begin(); it != sc.points.end(); ++it) take(*it);
  else
    for (auto it = sc.points.rbegin(); it != sc.points.rend(); ++it) take(*it);
  // The map needs its first two points to reach zero speed at a positive |command|.
  if (points.size() >= 2 && !(direction * CharacteristicZeroCrossing(points) > 0)) points.clear();
  if (points.size() < 2) points.clear();
  return points;
}

}  // namespace rigmpc
