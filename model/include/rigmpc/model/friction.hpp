#pragma once
// The drives' static input maps (model/static_input_map.hpp): a command u moves the shaft only by
// its effective part v = Effective(u). By default that is the dead zone (the report's +-1.04 V for
// motor 1 and +-1.0 V for motor 2), Effective(u) = sign(u) max(|u| - dz, 0); with a motor's
// identified static characteristic (plant.motors[i].static_characteristic, per direction) it is the
// Hammerstein inverse of the measured characteristic, so that the linear model's steady state is the
// measured speed at every command of the sweep.
// The MPC works in effective commands v and sends Compensate(v) = v + D(|v|) tanh(v / smoothing)
// (at f = 0 below), D = U - identity the map's offset (dz for the dead zone): the inverse, smoothed
// near zero so that a command that hovers around zero does not chatter between +D and -D. Away
// from the smoothing band Effective(Compensate(v)) = v. The estimator turns the applied commands
// back into effective ones, so that its disturbance estimate carries only the brake and what the
// linear model misses.
// Each map is measured with the shaft turning the way the command pushes. A command against the
// rotation (braking: the MPC's reverse push) keeps its sign's dead zone but acts with the rotation's
// incremental gain, as the models are per speed sign (G1+ / G1-): the map scaled by the ratio of the
// two maps' slopes past their last points (the Region overloads; 1 for dead zones). Without it the
// reverse push of motor 1 at 2.5 V was predicted 14 % stronger than the emulator's, and the
// disturbance estimate it left behind made the 2.5 -> 2 V step overshoot.
//
// The friction's structure: the static maps cannot tell a dead band in each drive from a Coulomb
// friction once on the shaft, as both take the same offset off a command that pushes along the
// motion. They differ where a command opposes the rotation (a dead band takes the offset off the
// braking command, a shaft friction adds it: 2 dz apart) and where both drives push (one offset
// less on the shaft). The model holds a shaft fraction f in [0, 1]: the drives' maps blended with
// the identity, (1 - f) Effective + f u, and f dz_1 of Coulomb friction against the motion
// (MotionFriction). f = 0 is per drive, 1 on the shaft; the estimator learns f from the braking
// ticks (estimator/speed_estimator.hpp), starting from plant.friction.
//
// The friction's size: a scale k in [kMinFrictionScale, kMaxFrictionScale] of the config's. Each
// drive map is shifted by (1 - k) of its dead zone (V(|u| + (1 - k) dz)), and the shaft friction is
// f k dz_1; every dz above is then k dz. The estimator learns k below 1 from a disturbance that aids
// the motion, above 1 from braking weaker than the config's dead bands allow.

#include <array>
#include <cmath>
#include <tuple>    // std::tie of EffectiveCommandRange in the MPC forms
#include <utility>

#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/static_input_map.hpp"

namespace rigmpc {

/// The map of one motor in one direction (+1: u > 0, -1: u < 0): the identified static
/// characteristic when the config has one, else the dead zone.
StaticInputMap MakeStaticInputMap(const MotorConfig& motor, int direction);

/// The effective command range [Effective(command_min), Effective(command_max)] of motor i, the
/// MPC's input bounds; [command_min, command_max] when the feedforward is off.
std::pair<double, double> EffectiveCommandRange(const MotorConfig& motor, bool friction_feedforward);

class FrictionModel {
 public:
  FrictionModel() = default;
  FrictionModel(const PlantConfig& plant, double smoothing);

  /// What reaches the shaft of command u on motor i [V], turning the way u pushes.
  double Effective(int i, double u) const noexcept {
    return Blend(DriveEffective(i, u), u);
  }
  /// ... and with the shaft in `region`: a command against the rotation (braking) has its command
  /// sign's dead zone and the rotation's incremental gain, the ratio of the two maps' slopes past
  /// their last points (1 for dead zones).
  double Effective(int i, double u, Region region) const noexcept {
    return Blend(DriveEffective(i, u, region), u);
  }
  /// The drives' own part of Effective, as if all the friction were in the drives (f = 0).
  double DriveEffective(int i, double u) const noexcept {
    const StaticInputMap& m = map(i, u);
    return std::copysign(m.Effective(std::abs(u) + Relief(m)), u) + 0.0;
  }
  double DriveEffective(int i, double u, Region region) const noexcept {
    return DriveEffective(i, u) * (Opposes(u, region) ? brake_ratio(i, region) : 1.0);
  }
  /// The command that makes motor i deliver the effective command v (smoothed inverse) [V].
  double Compensate(int i, double v) const noexcept { return Inverse(i, v, v, 1.0); }
  /// ... with the shaft in `region`: Effective(i, Compensate(i, v, region), region) = v away from
  /// the smoothing band, whatever the shaft fraction f (inside the dead band, where the blend has
  /// the slope f, too).
  double Compensate(int i, double v, Region region) const noexcept {
    return Compensate(i, v, v, region);
  }
  /// ... with the side and size of the inverse taken at `push` instead of v: the MPC passes motor
  /// 1's v shifted by a hysteresis band toward the side it keeps (control/mpc_controller.hpp), so
  /// that the inverse does not jump by twice the dead zone each time v crosses zero near a steady
  /// state. At push = v it is Compensate(i, v, region).
  double Compensate(int i, double v, double push, Region region) const noexcept {
    return Inverse(i, v, push, Opposes(push, region) ? brake_ratio(i, region) : 1.0);
  }
  /// The shaft's Coulomb friction f k dz_1 against the speed w, in motor-1 command volts, its sign
  /// smoothed over kMotionSignBand (a speed inside the tachometer's noise has no known sign).
  static constexpr double kMotionSignBand = 0.05;  // [V]
  double MotionFriction(double w) const noexcept {
    if (shaft_fraction_ == 0.0) return 0.0;
    return shaft_fraction_ * friction_scale_ * shaft_friction_ * std::tanh(w / kMotionSignBand);
  }
  /// d Effective / d f of motor i's command u, and d MotionFriction / d f (the estimator's regressor).
  double EffectivePerShaftFraction(int i, double u, Region region) const noexcept {
    return u - DriveEffective(i, u, region);
  }
  double MotionFrictionPerShaftFraction(double w) const noexcept {
    return friction_scale_ * shaft_friction_ * std::tanh(w / kMotionSignBand);
  }
  /// The fraction f of the friction that acts on the shaft: 0 per drive, 1 on the shaft.
  double shaft_fraction() const noexcept { return shaft_fraction_; }
  void set_shaft_fraction(double f) noexcept { shaft_fraction_ = f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f); }
  /// The friction's size as a scale k in [kMinFrictionScale, kMaxFrictionScale] of the configured
  /// one: every drive's dead band (its map shifted by (1 - k) of its dead zone) and the shaft
  /// friction are k times theirs.
  void set_friction_scale(double k) noexcept {
    if (std::isfinite(k))
      friction_scale_ = k < kMinFrictionScale ? kMinFrictionScale : (k > kMaxFrictionScale ? kMaxFrictionScale : k);
  }
  double friction_scale() const noexcept { return friction_scale_; }
  static constexpr double kMinFrictionScale = 0.25;
  static constexpr double kMaxFrictionScale = 1.5;
  /// Motor 1's configured dead zone, the unit of the shaft friction and of the friction's size [V].
  double shaft_friction() const noexcept { return shaft_friction_; }
  /// The effective command range of motor i at the current shaft fraction and size: the drive map's range
  /// blended with the command range (the QP's bounds).
  std::pair<double, double> EffectiveRange(int i, double command_min, double command_max) const noexcept {
    return {Effective(i, command_min), Effective(i, command_max)};
  }
  /// The config's dead zone in the direction of u (the plain dead zone, or where the map reaches
  /// zero), whatever the friction's size [V].
  double dead_zone(int i, double u = 1.0) const noexcept { return map(i, u).dead_zone(); }
  double smoothing() const noexcept { return smoothing_; }

 private:
  double Blend(double drive, double u) const noexcept {
    return shaft_fraction_ == 0.0 ? drive : (1.0 - shaft_fraction_) * drive + shaft_fraction_ * u;
  }
  // The blend's inverse at `push`, split into its slope past the dead band and the offset that the
  // smoothing fades to zero at v = 0. It must be exact where the loop holds a speed: an inverse that
  // delivers other than v there holds the speed off the reference by that error over the loop gain,
  // and the estimator, which inverts nothing, does not see it (docs/plant_family.md, 7.).
  double Inverse(int i, double v, double push, double drive_ratio) const noexcept {
    const double f = shaft_fraction_;
    const double ratio = Blend(drive_ratio, 1.0);
    // With a relief r the drive map is V(|u| + r): solve the blend at |push| + f r, take r back off.
    const StaticInputMap& m = map(i, push);
    const double r = Relief(m);
    const double a = std::abs(push) + f * r;
    const double offset = m.BlendedOffset(a, (1.0 - f) * drive_ratio, f, ratio) + f * r / ratio - r;
    return v / ratio + offset * std::tanh(push / ratio / smoothing_);
  }
  // The part of a map's dead band that a friction scale below 1 takes away (negative above 1: the
  // band widens) [V].
  double Relief(const StaticInputMap& m) const noexcept { return (1.0 - friction_scale_) * m.dead_zone(); }
  static bool Opposes(double u, Region region) noexcept {
    return region == Region::kPositive ? u < 0 : u > 0;
  }
  const StaticInputMap& map(int i, double u) const noexcept {
    return maps_[static_cast<std::size_t>(i)][u < 0 ? 1 : 0];
  }
  // The rotation's slope over the command's: region positive brakes with a negative command.
  double brake_ratio(int i, Region region) const noexcept {
    const auto& m = maps_[static_cast<std::size_t>(i)];
    return region == Region::kPositive ? m[0].slope() / m[1].slope() : m[1].slope() / m[0].slope();
  }

  std::array<std::array<StaticInputMap, 2>, 2> maps_{};  // [motor][positive, negative]
  double smoothing_{0.05};
  double shaft_friction_{0.0};  // all of the friction on the shaft: motor 1's dead zone [motor-1 command V]
  double shaft_fraction_{0.0};
  double friction_scale_{1.0};
};

}  // namespace rigmpc
