#pragma once
// What goes to the rig and what comes back, one tick each: the plant interface's vocabulary
// (model/plant.hpp), shared by every backend and by the emulator.
#include <cstdint>

namespace rigmpc {

struct RigCommand {
  double u1{};
  double u2{};
  double brake{};
  bool enable{true};
};

struct RigMeasurement {
  double t{};            // time of the sample [s]
  double speed{};        // tachometer [V], noisy and quantized
  std::int16_t pos1{};   // raw counts, wrapping
  std::int16_t pos2{};
};

}  // namespace rigmpc
