#pragma once
// The metrics' time-optimal bound (docs/design.md): the shortest settling that the command limits
// allow on the emulator. From a steady speed `from`, both motors go to their limit toward `to`
// (the brake held at its value), until the true shaft speed is within `tol` of `to`; then a hold
// command keeps it there (every feasible speed has one), so that first entry into the band is the
// bound. No controller can settle earlier than this on the same emulator (up to the tachometer
// noise, which the bound ignores), so settling_s / bound_s >= ~1 measures how much of the
// actuators' authority a controller uses.

#include <map>
#include <mutex>
#include <tuple>

#include "rigmpc/control/metrics.hpp"
#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {

/// The bound [s], at tick resolution; NaN if the band is not reached within max_time_s.
double TimeOptimalSettling(const EmulatorConfig& emulator, const PlantConfig& plant, double from, double to,
                           double brake, double tol, double max_time_s = 5.0);

/// A StepBoundFn on a fixed emulator and plant that caches each (from, to, brake, tol).
StepBoundFn MakeTimeOptimalBound(const EmulatorConfig& emulator, const PlantConfig& plant);

}  // namespace rigmpc
