#pragma once
// System identification of the report's first-order models (section 1.3): the least-squares fit of
// a step response, and the search of a log for the step experiments it holds.
//
// The step model, with the command stepping by du at t0 from an operating point (u0, y0):
//   y(t) = y0                                         t <  t0
//   y(t) = y0 + A0 du (1 - exp(-(t - t0) / tau))      t >= t0
// A0, tau and y0 are fitted together by Levenberg-Marquardt over every sample of the window (not the
// 63 % read-off of the report); the operating point is (u0, y0).

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "rigmpc/model/identify_log.hpp"
#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {

/// "G1+", "G2-", ...: the report's name of motor 1|2's model for the speed's sign.
std::string ModelName(int motor, int direction);

/// The step response above at time t.
double FirstOrderStep(double t, double t0, double du, double A0, double tau, double y0) noexcept;

struct StepFit {
  double A0{};          // static gain [speed V / command V]
  double tau{};         // time constant [s]
  double y0{};          // speed before the step [V]
  double r2{};          // coefficient of determination of the fit over the window
  double rmse{};        // root mean square residual [V]
  int iterations{};
  bool converged{};
};

/// Fits A0, tau and y0 to the samples (t[i], y[i]) of a step of size du at t0 (t must increase and
/// hold samples on both sides of t0). Throws std::invalid_argument on sizes, du = 0 or no samples
/// after t0.
StepFit FitFirstOrderStep(std::span<const double> t, std::span<const double> y, double t0, double du);

/// One step experiment found in a log and fitted.
struct IdentifiedStep {
  FirstOrderModel model;   // name G<motor><sign of the speed>, A0, tau, op_command = u0, op_speed = y0
  StepFit fit;
  int motor{};             // 1 or 2
  double t_step{};         // time of the step [s]
  double du{};             // step size [V]
  std::size_t first{};     // fit window: rows [first, last) of the log
  std::size_t last{};
  /// The dead zone that the model implies: |op_command| - |op_speed| / A0 [V].
  double implied_dead_zone() const { return std::abs(model.op_command) - std::abs(model.op_speed) / model.A0; }
};

struct StepSearchOptions {
  int motor{0};              // 1 or 2; 0 = both
  int direction{0};          // +1 or -1 (sign of the operating speed); 0 = both
  double min_hold{3.0};      // the command must hold this long before and after the step [s]
  double max_step{0.5};      // larger command changes are not small-signal steps [V]
  double min_speed{0.2};     // the operating speed must be away from rest [V]
  double pre_window{2.0};    // samples before the step that enter the fit (they fix y0) [s]
};

/// Every small step of one motor's command (the other motor's command held) that follows a held
/// operating point: the report's experiment (saturate, lower to the operating point, step). In log
/// order. The log's row k holds the command applied from t[k] on and the speed measured at t[k].
std::vector<IdentifiedStep> IdentifySteps(const IdentLog& log, const StepSearchOptions& options = {});

}  // namespace rigmpc
