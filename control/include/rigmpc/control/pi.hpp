#pragma once
// The report's PI controller (section 2), as a baseline.
//
// Design: Ti = tau cancels the plant pole; kp comes from a gain margin computed on the DISCRETE
// loop: the plant G(s) = A0 / (tau s + 1) behind a zero-order hold at Ts,
//   G(z) = A0 (1 - p) / (z - p),  p = exp(-Ts / tau),
// and the PI discretized by Tustin,
//   C(z) = kp (1 + Ts / (2 Ti) (z + 1) / (z - 1)).
// With Ti = tau the zero of C(z) sits within 1e-9 of p, so L(z) = C(z) G(z) is, to that accuracy,
// the pure discrete integrator kp A0 (1 - p) (1 + Ts / (2 Ti)) / (z - 1): its phase reaches -180 deg
// exactly at the Nyquist frequency pi / Ts (628 rad/s at 5 ms), where |z - 1| = 2. A 6 dB margin
// then puts the closed-loop pole at z = 0 (deadbeat). docs/baselines.md has the numbers, and why
// the report's kp = 24 / 709 rad/s cannot hold.
//
// Implementation (Tustin, back-calculation anti-windup):
//   e = r - y,  I += kp Ts / (2 Ti) (e + e_prev),  v = kp e + I,
//   (u1, u2) = share(v) clamped to the limits,   I += (Ts / Tt) (v_applied - v)
// where v is in motor-1 command volts and v_applied is the torque-equivalent of the clamped
// commands. The tracking time is Tt = tracking_ratio * Ti: with Tt = Ti, while the command is
// saturated the back-calculation cancels the integration of the error exactly and I relaxes toward
// the limit with the time constant Ti. A fast tracking (Tt ~ Ts) would be wrong for this high-gain
// loop (kp = 15: 6 V of error ask for 90 V): it drives I to v_limit - kp e, about -90 V, which the
// integrator then needs seconds to unwind. The report's baselines feed back the measurement y
// (ControlInput::y).

#include <array>
#include <complex>
#include <optional>
#include <string>
#include <string_view>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/control/region_selector.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

/// How the PI's one command v is shared between the two motors (config `pi.sharing`).
enum class MotorSharing {
  kMotor1,    // "motor1": u1 = v, u2 = 0 (the report's design, motor 1 alone)
  kSplit,     // "split": u1 = (1 - f) v, u2 = f v, f = pi.motor2_fraction; designed on that mix
  kOverflow,  // "overflow": u1 = v up to its limit, motor 2 adds the torque motor 1 cannot (R5)
};
const char* ToString(MotorSharing s) noexcept;

struct PiConfig {
  double gain_margin_db{6.0};       // kp from this gain margin of the discrete loop [dB]
  double report_kp{24.0};           // the report's kp, the "pi_report" tuning
  MotorSharing sharing{MotorSharing::kOverflow};
  double motor2_fraction{0.5};      // split only, in [0, 1]
  double tracking_ratio{1.0};       // back-calculation time constant Tt = tracking_ratio * Ti
  bool anti_windup{true};           // not in the YAML: tests switch it off to show the windup
};
/// Reads the `pi` section of config/rig.yaml; errors name file:line:col and pi.key.
PiConfig ParsePiConfig(const YamlNode& pi);

// ---- Math first: the discrete loop -------------------------------------------------------------

/// One PI loop on one first-order plant.
struct PiLoop {
  double A0{};   // plant static gain
  double tau{};  // plant time constant [s]
  double ts{};   // sample time [s]
  double Ti{};   // integral time [s]
  double kp{};
};

/// L(e^{j w Ts}) = C(z) G(z) at the angular frequency w [rad/s].
std::complex<double> PiOpenLoop(const PiLoop& loop, double w) noexcept;
/// T = L / (1 + L) at w [rad/s].
std::complex<double> PiClosedLoop(const PiLoop& loop, double w) noexcept;
/// The roots of the closed-loop characteristic polynomial (z - 1)(z - p) + kp c A0 (1 - p)(z - z0).
std::array<std::complex<double>, 2> PiClosedLoopPoles(const PiLoop& loop) noexcept;

struct GainMargin {
  double gain{};                    // 1 / |L| at the phase crossover (infinity if none)
  double db{};                      // 20 log10(gain)
  double phase_crossover_rad_s{};   // where the phase of L is -180 deg (NaN if none)
};
/// The gain margin of the discrete loop: every phase crossover in (0, pi/Ts] is found by a sweep
/// of `points` frequencies and refined by bisection on Im L = 0 (the end point pi/Ts, where L is
/// real, is checked exactly); the smallest margin wins.
GainMargin DiscreteGainMargin(const PiLoop& loop, int points = 2048);
/// The report's reading: the continuous loop with the ZOH as a half-sample delay exp(-s Ts/2).
GainMargin ContinuousDelayGainMargin(const PiLoop& loop);
/// The kp that gives `margin_db` on the discrete loop (L scales with kp).
double KpForGainMargin(PiLoop loop, double margin_db);
/// The first frequency below pi/Ts where |T| falls under -3 dB; NaN when it never does (the
/// closed loop then has no bandwidth a 5 ms loop could show).
double ClosedLoopBandwidth(const PiLoop& loop, int points = 4096);
/// max |T| over (0, pi/Ts] in dB (a resonance peak means ringing).
double ClosedLoopPeakDb(const PiLoop& loop, int points = 4096);

// ---- The design, per region of the gain schedule -----------------------------------------------

struct PiRegionDesign {
  PiLoop loop;                 // the plant the PI was designed on and its gains
  double ki_tustin{};          // kp Ts / (2 Ti): the integrator's gain per half sum of errors
  GainMargin margin;           // discrete
  GainMargin continuous_margin;// the report's continuous-with-delay reading
  double bandwidth_rad_s{};    // NaN if |T| stays above -3 dB up to Nyquist
  double peak_db{};
  std::array<std::complex<double>, 2> poles{};
  std::array<double, 2> b{};   // each motor's B entry A0_i / tau_i, for the torque equivalence
  double back_calculation{};   // min(Ts / Tt, 1), Tt = tracking_ratio * Ti; 0 without anti-windup
};

struct PiDesign {
  std::array<PiRegionDesign, 2> region;  // indexed by Index(Region)
  MotorSharing sharing{MotorSharing::kOverflow};
  double motor2_fraction{};
  double ts{};
};

/// Ti = tau of the designed-on plant (motor 1 for motor1/overflow, the motor mix for split);
/// kp = fixed_kp if given, else from config.gain_margin_db.
PiDesign DesignPi(const PlantConfig& plant, const PiConfig& config, std::optional<double> fixed_kp = {});

// ---- The controller ----------------------------------------------------------------------------

class PiController final : public Controller {
 public:
  PiController(std::string name, const PiDesign& design, const ControlLimits& limits);

  std::string_view name() const noexcept override { return name_; }
  /// The baselines read only the measurement; the estimator still models the friction so that its
  /// logged y_hat and d_hat (the brake) stay meaningful and its outlier test sees the real plant.
  bool uses_friction_model() const noexcept override { return true; }
  void Reset(double y0) noexcept override;
  ControlOutput Compute(const ControlInput& in) noexcept override;

  const PiDesign& design() const noexcept { return design_; }
  double integrator() const noexcept { return integrator_; }

 private:
  std::string name_;
  PiDesign design_;
  ControlLimits limits_;
  RegionSelector selector_;
  double integrator_{};
  double e_prev_{};
};

}  // namespace rigmpc
