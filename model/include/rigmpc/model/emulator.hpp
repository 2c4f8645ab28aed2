#pragma once
// The rig emulator: the nonlinear plant that every closed-loop test and comparison runs on.
//
// Shaft: tau_d * w' = -w - drag * w|w| + e1 + e2 - sign(w) * (coulomb + brake), tau_d by the sign of
// w. Drive i turns its command into an effort (in speed volts):
//   x       = max(|u_i| - dead_zone_i, 0),   x' = x + boost_i x / (1 + (x / knee_i)^p_i)^(1/p_i)
//   demand  = G_i(w) * x',  G_i(w) = gain_i * (1 + rise_i (|w| - |w_ref_i|))
//   e_i     = sign(u_i) * smooth_min(demand, stiffness * (saturation_speed - sign(u_i) w))
// a dead band of the command (the +-1.04 V / +-1.0 V dead zones the report saw), a command map that
// is (1 + boost) times steeper just past the dead band and nominal above a knee (a Hammerstein input
// nonlinearity: the static gain changes with the command, the pole does not, as in the report's
// section 1.4), a gain that may rise with |w| (which does feed back into the pole), and a voltage
// headroom against the back-EMF that makes the speed saturate near 6.5 V
// with one drive and near 6.7 V with both (smooth_min(a, h) = a / (1 + (a/h)^p)^(1/p), p the
// sharpness). Gains, rises and taus differ per drive and per sign, which gives G1+ / G1- / G2+ / G2-
// their differences. At rest the shaft sticks until the net effort exceeds the breakaway effort
// (motor 1's effort at +-1.5 V of command, per direction) plus the brake's holding effort; a zero crossing ends in
// that stuck state, which is how it avoids chattering. The brake opposes motion with
// gain_1 * |b| (motor 1's gain at its reference speed; it holds the shaft up to that at rest), or
// with that times |w| / reference speed under the viscous law (emulator_config.hpp, BrakeLaw).
// Sensors: tachometer with Gaussian noise and mV quantization; two position sensors that integrate
// the speed into wrapping int16 counts. Seeded, so runs are reproducible.
//
// The parameters in config/emulator.yaml are calibrated so that the report's identification
// experiments on the emulator return the report's models (docs/identify.md).
//
// Real-time safe: Step and Measure allocate nothing and never throw.

#include <array>
#include <cstdint>
#include <random>

#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/rig_signals.hpp"

namespace rigmpc {

class RigEmulator {
 public:
  static constexpr int kMaxDelayTicks = 64;

  RigEmulator(const EmulatorConfig& config, double ts);

  /// Back to rest at t = 0 with the seed of the config (or `seed`).
  void Reset();
  void Reset(std::uint64_t seed);
  /// Sets the shaft speed directly (tests and scenario starts); the shaft is then moving.
  void SetSpeed(double w) noexcept;

  /// Advances one sample time with `cmd` held (zero-order hold). A disabled command zeroes the drives.
  void Step(const RigCommand& cmd) noexcept;
  /// Samples the sensors at the current time.
  RigMeasurement Measure() noexcept;

  double time() const noexcept { return t_; }
  double speed() const noexcept { return w_; }          // true shaft speed [V]
  double angle() const noexcept { return angle_; }      // true integrated speed [V s]
  bool stuck() const noexcept { return stuck_; }
  double ts() const noexcept { return ts_; }
  const EmulatorConfig& config() const noexcept { return cfg_; }

  /// The effort of drive `i` at speed w for command u (the static map, exposed for tests).
  double DriveEffort(int i, double u, double w) const noexcept;
  /// The effort the brake command b opposes motion with.
  double BrakeEffort(double b, double w) const noexcept;

 private:
  double Derivative(double w, double effort, double brake_effort) const noexcept;

  EmulatorConfig cfg_;
  double ts_;
  double breakaway_effort_positive_;
  double breakaway_effort_negative_;
  double t_{};
  double w_{};
  double angle_{};
  bool stuck_{true};
  std::array<RigCommand, kMaxDelayTicks + 1> delay_line_{};
  int delay_head_{};
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace rigmpc
