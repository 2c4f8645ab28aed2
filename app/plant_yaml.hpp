#pragma once
// The plant section that `rigmpc identify --write` emits, and the rig config it goes into: the
// configuration the identification started from with its `plant:` block replaced, every other
// section (and its comments) as written, so that `rigmpc run --config FILE` runs on it.

#include <array>
#include <string>
#include <vector>

#include "rigmpc/model/identify.hpp"
#include "rigmpc/model/plant_config.hpp"

namespace rigmpc::app {

/// What one identification run found: step models (any of the four) and static characteristics.
struct Identified {
  std::vector<IdentifiedStep> steps;
  std::array<bool, 2> characteristic{false, false};  // motor i's characteristic was measured ...
  PlantConfig characteristics;                       // ... and is the one in this plant's motors[i]
};

/// "[[1.100, 1.187], [1.150, 2.782]]"
std::string CharacteristicYaml(const std::vector<CharacteristicPoint>& points);

/// The plant section: `base` with what was identified in place. A step-identified model replaces the
/// configured one and sets the motor's dead zone (the mean of the models' implied dead zones); the
/// configured static characteristic of that direction is dropped with it, as it belongs to the plant
/// it was measured on (a static run measures this one's). Comments say what is identified and what is
/// configured; `how` is the command line.
std::string PlantYaml(const Identified& found, const PlantConfig& base, const std::string& how);

/// `base_text` (a rig config) with its top-level `plant:` block replaced by `plant_yaml`; comment
/// lines right before the next section stay with it. Throws std::invalid_argument when there is no
/// top-level `plant:` line.
std::string ReplacePlantSection(const std::string& base_text, const std::string& plant_yaml);

}  // namespace rigmpc::app
