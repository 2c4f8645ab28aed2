#pragma once
// The static characteristic of a sweep (identify_experiment.hpp) as the friction model's input map
// (plant.motors[i].static_characteristic, model/friction.hpp): per direction, the points read from
// motion that are clearly moving and clearly below the saturation, by increasing |command|. Past
// the last of them the friction model goes on with the last segment's slope, so the saturated
// points (which only show the drive's voltage limit) stay out.

#include <vector>

#include "rigmpc/model/identify_experiment.hpp"
#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {

struct CharacteristicSelection {
  double min_speed{0.2};            // |speed| a point needs to count (the shaft clearly moving) [V]
  double saturation_fraction{0.85}; // ... and at most this fraction of the sweep's saturation speed
};

/// The points of direction +1 or -1; fewer than 2 when the sweep has too few unsaturated points
/// (then the config keeps the dead zone). At most kMaxCharacteristicPoints (those nearest the dead
/// zone).
std::vector<CharacteristicPoint> SelectCharacteristic(const StaticCharacteristic& sc, int direction,
                                                      const CharacteristicSelection& selection = {});

}  // namespace rigmpc
