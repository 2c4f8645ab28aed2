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
  // The drive's command nonlinearity (a Hammerstein input map), per sign of the command: just past
  // the dead band the drive turns a volt of command into (1 + boost) times the nominal current, and
  // above boost_knee volts past the dead band into the nominal again, joined by a smooth knee:
  //   x' = x + boost * x / (1 + (x / boost_knee)^boost_sharpness)^(1 / boost_sharpness),
  // x = |u| - dead_zone. Above the knee the drive carries a constant extra boost * boost_knee of
  // command. boost = 0 is a plain dead band. It changes the static gain with the command and leaves
  // the pole alone (section 1.4: A0 = 30 near 1.2 V with the same pole as G1+).
  double boost_positive{0.0};
  double boost_negative{0.0};
  double boost_knee{0.15};
  double boost_sharpness{4.0};
};

/// How the brake command b turns into an opposing effort (motor-1 gain G at its reference speed):
/// kCoulomb: G |b| whatever the speed (a friction brake: it holds the shaft at rest up to that);
/// kViscous: G |b| |w| / brake_reference_speed (an eddy-current brake: nothing at rest).
enum class BrakeLaw { kCoulomb, kViscous };

struct EmulatorConfig {
  std::uint64_t seed{1};
  int substeps{10};                     // integration steps per tick
  double tau_positive{1.9875};          // shaft time constant, w >= 0 [s]
  double tau_negative{1.9300};          // shaft time constant, w < 0 [s]
  double breakaway_command{1.5};        // motor-1 command that frees the shaft from rest [V]
  double coulomb_effort{0.3};           // kinetic friction of the shaft, opposes motion [effort V]
  double quadratic_drag{0.00351};       // windage: a loss of quadratic_drag * w * |w| [effort V / V^2]
  // Speed saturation: each drive's effort is the smooth minimum of its demand and its voltage
  // headroom against the back-EMF, stiffness * (saturation_speed -+ w), with the given sharpness
  // (larger is closer to a hard minimum); one drive alone then saturates near 6.5 V.
  double saturation_speed{6.7574};
  double saturation_stiffness{34.9522};
  double saturation_sharpness{20.0};
  // config/emulator.yaml's calibrated drives (docs/identify.md).
  std::array<DriveParams, 2> drives{
      DriveParams{20.885, 25.127, 2.15, -1.494, 1.0551, 1.0303, -0.0044, -0.0055, 0.5682, 0.0211, 0.1407, 10.973},
      DriveParams{23.465, 24.906, 2.4, -2.51, 0.9844, 0.9872, -0.0325, 0.0196, 0.0, 0.0032, 0.1491, 4.0}};
  double tach_noise_std{0.01};          // [V]
  double tach_quantum{0.001};           // [V] (the CAN frame carries mV)
  double counts_per_volt_second{200.0}; // position sensors: raw counts per (speed V * s)
  double position_noise_counts{0.5};
  BrakeLaw brake_law{BrakeLaw::kCoulomb};
  double brake_scale{1.0};              // the brake's effort per V of command, relative to motor 1's gain
  double brake_reference_speed{3.0};    // kViscous: the speed at which it equals the Coulomb law [V]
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
