#pragma once
// The metrics of docs/design.md, one definition for every report (`rigmpc run`, `compare`, tests).
//
// Events come from the scenario's segments (DetectEvents): a reference hold whose value differs
// from the value before it is a step; a brake hold that changes the brake, or a brake ramp, is a
// brake event; a reference sine is a sine. Each event's window runs to the next reference or brake
// segment (or the end of the run).
//
// The speed y is the measurement smoothed by a centred moving average of `smoothing_ticks`
// (5 ticks = +-10 ms) for the band and peak checks; the RMS error uses the raw measurement.
//   settling time: from the step until |y - r| stays within max(2 % of |step|, 0.05 V) to the end
//     of the window; "stays" needs the band held for at least `settle_hold_s`, else not settled.
//   overshoot: the peak past the new reference in the step's direction, % of |step|, of the
//     emulator's own speed (TickRecord::y_true, unsmoothed: it has no noise, and a smoothing would
//     hide a landing that rings) when every record has it, else of the smoothed y. The smoothing
//     leaves the noise a std of 0.45 of the tachometer's, and over a window of a second its peaks
//     reach 2.5 of that: 0.022 V at twice the calibrated noise, against an overshoot bound of
//     0.025 V.
//   disturbance recovery: from a brake event until |y - r| stays within max(2 % |r|, 0.05 V);
//     peak deviation: max |y - r| in the window.
//   4 Hz tracking: least squares fit of c + a sin(w t) + b cos(w t) to y and to r over the largest
//     whole number of periods after `sine_transient_s`; gain (dB) and phase (deg) of y relative to r.
//   smoothness: RMS of y - r and total variation of u (|du1| + |du2| summed) per second, over the
//     steady windows: reference and brake both holding, at least `steady_after_s` after the last
//     change of either.
//   motor-2 share: sum |u2| / sum (|u1| + |u2|), in the steady windows and over the whole run; for
//     R5 ("only when needed") also over the steady samples where motor 1 has headroom
//     (|u1| < motor1_headroom).
//   time-optimal bound: the shortest settling the command limits allow (MetricsOptions::step_bound,
//     see time_optimal.hpp); each step's settling time is also given as a ratio to it.
// A metric that does not exist (a step that does not settle, no steady window) is NaN.

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "rigmpc/model/scenario.hpp"
#include "rigmpc/model/tick_record.hpp"

namespace rigmpc {

struct ScenarioEvent {
  enum class Kind { kStep, kBrake, kSine };
  Kind kind{Kind::kStep};
  double t{};        // start [s]
  double t_end{};    // end of its window [s]
  double from{};     // step: reference before; brake: brake before
  double to{};       // step: reference after; brake: brake after (a ramp's target)
  double r{};        // brake: the reference during the event
  bool ramp{false};  // brake: a ramp rather than a step
  double offset{}, amplitude{}, freq_hz{};  // sine
};
/// The events of a scenario, in time order.
std::vector<ScenarioEvent> DetectEvents(const Scenario& scenario);

/// The shortest settling time [s] from a steady `from` to within `tol` of `to` with the brake at
/// `brake`, NaN when none; see time_optimal.hpp.
using StepBoundFn = std::function<double(double from, double to, double brake, double tol)>;

struct MetricsOptions {
  double ts{0.005};
  double step_rel_tol{0.02};     // settling band: max(rel * |step|, abs_tol)
  double brake_rel_tol{0.02};    // recovery band: max(rel * |r|, abs_tol)
  double abs_tol{0.05};          // [V]
  double settle_hold_s{0.1};     // the band must hold at least this long to count as settled
  int smoothing_ticks{5};        // centred moving average of y for the band and peak checks (odd)
  double sine_transient_s{0.5};  // skipped at the start of a sine before the fit
  double steady_after_s{0.5};    // steady windows start this long after a change
  // A controller with a preview moves before a reference change; event windows and steady windows
  // end this long before the next reference change so that anticipation does not count as error.
  // Brake changes are not previewed. Set it to the longest preview of the controllers compared.
  double preview_s{0.1};
  double motor1_headroom{2.3};   // [V]: below this |u1| motor 1 could give more, motor 2 is not needed
  StepBoundFn step_bound;        // optional
};

struct StepMetric {
  double t{}, from{}, to{};
  double settling_s{};       // NaN: did not settle in its window
  double overshoot_pct{};
  double bound_s{};          // time-optimal bound, NaN when not computed
  double settling_ratio{};   // settling_s / bound_s
};
struct BrakeMetric {
  double t{}, from{}, to{}, r{};
  bool ramp{false};
  double recovery_s{};       // NaN: did not recover in its window
  double peak_dev{};         // [V]
};
struct SineMetric {
  double t{}, offset{}, amplitude{}, freq_hz{};
  double gain_db{};          // NaN when the window holds no whole period after the transient
  double phase_deg{};
  int periods{};
};
struct RunMetrics {
  std::vector<StepMetric> steps;
  std::vector<BrakeMetric> brakes;
  std::vector<SineMetric> sines;
  double rms_error_steady{};
  double u_tv_per_s{};           // steady windows
  double u_tv_per_s_overall{};
  double motor2_share_steady{};
  double motor2_share_headroom{};  // steady samples with |u1| < motor1_headroom (R5)
  double motor2_share_overall{};
  double steady_s{};             // total length of the steady windows [s]
};

RunMetrics ComputeMetrics(std::span<const TickRecord> records, const Scenario& scenario,
                          const MetricsOptions& options);

// ---- The primitives, on plain arrays (t, y sampled at the same instants) ------------------------

/// Centred moving average of `window` samples (odd); NaN samples are skipped.
std::vector<double> Smooth(std::span<const double> y, int window);
/// Time from t0 until |y - r| stays within tol up to t_end, over samples with t0 <= t < t_end.
/// 0 if never outside; NaN if the band is not held for hold_s before t_end.
double SettlingTime(std::span<const double> t, std::span<const double> y, std::span<const double> r, double t0,
                    double t_end, double tol, double hold_s);
/// max(0, peak of dir (y - to)) / |to - from| * 100 over t0 <= t < t_end.
double OvershootPct(std::span<const double> t, std::span<const double> y, double t0, double t_end, double from,
                    double to);

struct SinusoidFit {
  double offset{}, amplitude{}, phase_rad{};   // x ~ offset + amplitude sin(w (t - t_ref) + phase)
  bool ok{false};
};
/// Least squares over t0 <= t < t1, with t_ref = t0.
SinusoidFit FitSinusoid(std::span<const double> t, std::span<const double> x, double freq_hz, double t0, double t1);
/// 20 log10 of the amplitude ratio and the phase difference of y relative to r, wrapped to (-180, 180].
void GainPhase(const SinusoidFit& y, const SinusoidFit& r, double& gain_db, double& phase_deg);

}  // namespace rigmpc
