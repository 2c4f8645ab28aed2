#pragma once
// The rig as the report identified it: per motor and per speed sign, G(s) = A0 / (tau s + 1)
// around an operating point; command and speed limits; the sample time.

#include <array>
#include <string>
#include <vector>

#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

/// One identified first-order model, G(s) = A0 / (tau s + 1), valid around (op_command, op_speed).
struct FirstOrderModel {
  std::string name;       // "G1+", ...
  double A0{};            // static gain [speed V / command V]
  double tau{};           // time constant [s]
  double op_command{};    // operating point command [V]
  double op_speed{};      // operating point speed [V]
};

/// The region of the gain schedule: the sign of the shaft speed picks G1+/G2+ or G1-/G2-.
enum class Region { kPositive = 0, kNegative = 1 };
/// Speeds >= 0 belong to the positive region.
constexpr Region RegionOf(double speed) noexcept {
  return speed >= 0.0 ? Region::kPositive : Region::kNegative;
}

/// One point of the static characteristic (figure 1.1): the steady speed a held command keeps the
/// shaft at once it moves (from motion), this motor alone.
struct CharacteristicPoint {
  double command{};       // [V]
  double speed{};         // [V]
};

struct MotorConfig {
  double command_min{-2.5};   // [V]
  double command_max{2.5};    // [V]
  double dead_zone{1.0};      // Coulomb friction seen from this motor's command [V]
  FirstOrderModel positive;
  FirstOrderModel negative;
  // Optional (plant.motors[i].static_characteristic): the measured characteristic per direction, by
  // increasing |command|, only unsaturated points. Empty: the friction model is the dead zone.
  std::vector<CharacteristicPoint> characteristic_positive;
  std::vector<CharacteristicPoint> characteristic_negative;

  const FirstOrderModel& model(Region r) const { return r == Region::kPositive ? positive : negative; }
  const std::vector<CharacteristicPoint>& characteristic(Region r) const {
    return r == Region::kPositive ? characteristic_positive : characteristic_negative;
  }
};

/// The command of a characteristic where its first two points extrapolate to zero speed (the
/// dead zone the map implies) [V, signed]; needs two points.
double CharacteristicZeroCrossing(const std::vector<CharacteristicPoint>& points);
/// At most this many points per direction (the friction model's fixed-size table).
inline constexpr std::size_t kMaxCharacteristicPoints = 32;

struct PlantConfig {
  double ts{0.005};           // sample time [s]
  double speed_limit{6.5};    // feasible |speed| [V]
  // Ticks between writing a command and the drives applying it (bus and drive latency), when known:
  // the estimator and the MPC predict through it. 0 when not stated.
  int command_delay_ticks{0};
  // Where the friction acts (plant.friction): per_drive, a dead band of each drive's command (the
  // report's dead zones, each motor identified alone), or shaft, a Coulomb friction that opposes the
  // motion once whatever drives it, of motor 1's dead zone (model/friction.hpp).
  bool friction_on_shaft{false};
  std::array<MotorConfig, 2> motors;
};
/// The largest command delay a controller predicts through [ticks].
inline constexpr int kMaxCommandDelayTicks = 8;
/// The most command delay beyond plant.command_delay_ticks that the estimator learns [ticks].
inline constexpr int kMaxUnstatedDelayTicks = 2;

/// Reads the `plant` section; every error names file, line, column and key path. The command
/// limits keep within the drive rating and the speed limit within the feasible speed (hard limits,
/// model/hard_limits.hpp).
PlantConfig ParsePlantConfig(const YamlNode& plant);
/// The report's values (docs/design.md, "The report's models"), as config/rig.yaml holds them.
PlantConfig ReportPlantConfig();

}  // namespace rigmpc
