#pragma once
// Parameters of the rig emulator (config/emulator.yaml). Units: speeds and "effort" in tachometer
// volts, commands in volts, times in seconds. Effort is the steady speed a drive would hold against
// the shaft's viscous loss alone: the shaft obeys tau * w' = -w + sum(effort) - losses.

#include <array>
#include <cstdint>
#include <string>

#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

/// One drive (current amplifier + motor), per direction of the shaft where it differs.
struct DriveParams {
  // Static gain near the reference speed, for positive and negative shaft speed [V/V].
  double gain_positive{24.88};
  double gain_negative{24.31};
  // The speeds at which those gains hold [V] (the report's operating points).
  double reference_speed_positive{2.15};
  double reference_speed_negative{-1.494};
  // Commands inside +-dead_zone move nothing (drive dead band and the friction seen from it) [V].
  double dead_zone_positive{1.04};
  double dead_zone_negative{1.04};
  // Relative rise of the gain per V of |w| above |reference_speed|, per sign of w [1/V]; the factor
  // 1 + rise (|w| - |w_ref|) is kept within [0.5, 2].
  double gain_rise_positive{0.0};
  double gain_rise_negative{0.0};
};

struct EmulatorConfig {
  std::uint64_t seed{1};
  int substeps{10};                     // integration steps per tick
  double tau_positive{1.6394};            // shaft time constant, w >= 0 [s]
  double tau_negative{1.9311};            // shaft time constant, w < 0 [s]
  double breakaway_command{1.5};        // motor-1 command that frees the shaft from rest [V]
  double coulomb_effort{0.3};           // kinetic friction of the shaft, opposes motion [effort V]
  double quadratic_drag{0.02394};           // windage: a loss of quadratic_drag * w * |w| [effort V / V^2]
  // Speed saturation: each drive's effort is the smooth minimum of its demand and its voltage
  // headroom against the back-EMF, stiffness * (saturation_speed -+ w), with the given sharpness
  // (larger is closer to a hard minimum); one drive alone then saturates near 6.5 V.
  double saturation_speed{6.8531};
  double saturation_stiffness{25.0};
  double saturation_sharpness{20.0};
  // config/emulator.yaml's calibrated drives (docs/identify.md).
  std::array<DriveParams, 2> drives{DriveParams{21.320, 25.006, 2.15, -1.494, 1.0099, 1.0266, 0.0686, 0.0243},
                                    DriveParams{18.737, 24.266, 2.4, -2.51, 0.9487, 0.9784, 0.0444, 0.0526}};
  double tach_noise_std{0.01};          // [V]
  double tach_quantum{0.001};           // [V] (the CAN frame carries mV)
  double counts_per_volt_second{200.0}; // position sensors: raw counts per (speed V * s)
  double position_noise_counts{0.5};
  int command_delay_ticks{0};           // transport delay of the commands
  double heartbeat_timeout{0.3};        // the rig zeroes the motors after this long without commands [s]
};

EmulatorConfig DefaultEmulatorConfig();
/// Reads the `emulator` section of config/emulator.yaml.
EmulatorConfig ParseEmulatorConfig(const YamlNode& emulator);

}  // namespace rigmpc

namespace rigmpc {
/// Loads config/emulator.yaml (top-level key `emulator`).
EmulatorConfig LoadEmulatorConfig(const std::string& path);
}  // namespace rigmpc
