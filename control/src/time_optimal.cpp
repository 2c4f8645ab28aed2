#include "rigmpc/control/time_optimal.hpp"

#include <cmath>
#include <limits>
#include <memory>

#include "rigmpc/model/emulator.hpp"

namespace rigmpc {

double TimeOptimalSettling(const EmulatorConfig& emulator, const PlantConfig& plant, double from, double to,
                           double brake, double tol, double max_time_s) {
  RigEmulator emu(emulator, plant.ts);
  emu.Reset();
  if (from != 0.0) emu.SetSpeed(from);  // at 0 the shaft starts at rest (stiction)
  const bool up = to > from;
  const RigCommand full{up ? plant.motors[0].command_max : plant.motors[0].command_min,
                        up ? plant.motors[1].command_max : plant.motors[1].command_min, brake, true};
  const long max_ticks = std::lround(max_time_s / plant.ts);
  for (long k = 0; k <= max_ticks; ++k) {
    if (std::abs(emu.speed() - to) <= tol) return static_cast<double>(k) * plant.ts;
    // Past the target without entering the band (a band narrower than one tick's change): the
    // first sample past it is the bound.
    if (up ? emu.speed() > to : emu.speed() < to) return static_cast<double>(k) * plant.ts;
    emu.Step(full);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

StepBoundFn MakeTimeOptimalBound(const EmulatorConfig& emulator, const PlantConfig& plant) {
  struct Cache {
    std::mutex mutex;
    std::map<std::tuple<double, double, double, double>, double> values;
  };
  auto cache = std::make_shared<Cache>();
  return [emulator, plant, cache](double from, double to, double brake, double tol) {
    const auto key = std::make_tuple(from, to, brake, tol);
    {
      std::lock_guard<std::mutex> lock(cache->mutex);
      if (const auto it = cache->values.find(key); it != cache->values.end()) return it->second;
    }
    const double v = TimeOptimalSettling(emulator, plant, from, to, brake, tol);
    std::lock_guard<std::mutex> lock(cache->mutex);
    cache->values[key] = v;
    return v;
  };
}

}  // namespace rigmpc
