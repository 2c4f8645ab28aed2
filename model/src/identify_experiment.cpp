#include "rigmpc/model/identify_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace rigmpc {
namespace {

Segment Hold(double t, double value) {
  Segment s;
  s.t = t;
  s.value = value;
  return s;
}

// An open-loop scenario that drives `motor` with `commands` (holds) and leaves the other at zero.
Scenario OneMotorScenario(std::string name, int motor, std::vector<Segment> commands, double duration) {
  if (motor != 1 && motor != 2) throw std::invalid_argument("identification: motor must be 1 or 2");
  Scenario s;
  s.name = std::move(name);
  s.duration = duration;
  s.open_loop = true;
  s.reference = Profile({Segment{}});
  s.brake = Profile({Segment{}});
  (motor == 1 ? s.u1 : s.u2) = Profile(std::move(commands));
  (motor == 1 ? s.u2 : s.u1) = Profile({Segment{}});
  return s;
}

// The mean speed of the samples in [from, to) (the last `to - from` seconds of a hold ending at to).
double MeanSpeed(const IdentLog& log, double from, double to) {
  constexpr double kEps = 1e-9;
  const auto first = std::lower_bound(log.t.begin(), log.t.end(), from - kEps);
  const auto last = std::lower_bound(log.t.begin(), log.t.end(), to - kEps);
  if (first >= last) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  for (auto it = first; it != last; ++it) sum += log.y[static_cast<std::size_t>(it - log.t.begin())];
  return sum / static_cast<double>(last - first);
}

}  // namespace

std::string StepExperiment::name() const {
  return ModelName(motor, direction);
}

std::array<StepExperiment, 4> ReportStepExperiments() {
  std::array<StepExperiment, 4> e{};
  e[0].motor = 1; e[0].direction = +1; e[0].op_command = 1.13; e[0].step = 0.13;  // section 1.3
  e[1].motor = 1; e[1].direction = -1; e[1].op_command = 1.1;  e[1].step = 0.10;  // section 1.5
  e[2].motor = 2; e[2].direction = +1; e[2].op_command = 1.1;  e[2].step = 0.10;
  e[3].motor = 2; e[3].direction = -1; e[3].op_command = 1.1;  e[3].step = 0.10;
  return e;
}

StepExperiment ReportValidationExperiment() {
  StepExperiment e;
  e.motor = 1;
  e.direction = +1;
  e.op_command = 1.2;
  e.step = -0.05;
  return e;
}

Scenario StepExperimentScenario(const StepExperiment& e) {
  if (e.direction != 1 && e.direction != -1) throw std::invalid_argument("step experiment: direction must be +1 or -1");
  std::string stem = e.name();
  stem.back() = e.direction > 0 ? 'p' : 'm';
  return OneMotorScenario("step_" + stem, e.motor,
                          {Hold(0.0, e.direction * e.saturate_command), Hold(e.saturate_time, e.u0()),
                           Hold(e.t_step(), e.u1())},
                          e.duration());
}

namespace {

constexpr double kMinFitTicks = 10.0;         // the fitted time constant at least this many ticks
constexpr double kMinAnswerResiduals = 5.0;   // the step's answer A0 du at least this many fit residuals
constexpr double kMaxFitWindowShare = 0.5;    // and at most this share of the response's window

std::string Num(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

void CheckIdentifiedStep(const IdentifiedStep& s, double response_s, double ts, double speed_limit,
                         const std::string& what) {
  const std::string at = what + " (at " + Num(s.model.op_speed, 2) + " V of speed)";
  if (std::abs(s.model.op_speed) > kUsableSpeedShare * speed_limit)
    throw StepExperimentError(StepExperimentError::Kind::kNoResponse,
                              at + " runs within " + Num(100.0 * (1.0 - kUsableSpeedShare), 0) + " % of the speed's limit (" +
                                  Num(speed_limit, 2) + " V), where the back-EMF flattens the gain: choose a smaller op_command");
  // A first-order answer the window resolves: well above the fit's residual, with a time constant
  // between a few ticks and half the response's window. An operating point at the back-EMF limit
  // answers a step with next to nothing, and the fit then returns a gain near zero or a time
  // constant at its bounds.
  const double tau = s.model.tau, answer = s.model.A0 * std::abs(s.du);
  if (!(answer > kMinAnswerResiduals * s.fit.rmse))
    throw StepExperimentError(StepExperimentError::Kind::kNoResponse,
                              at + ": its answer, A0 du = " + Num(answer, 4) + " V, is not above " +
                                  Num(kMinAnswerResiduals, 0) + " x the fit's residual (" + Num(s.fit.rmse, 4) +
                                  " V): is the operating point at the speed's limit? Choose a smaller op_command, or a larger step");
  if (!(tau > kMinFitTicks * ts))
    throw StepExperimentError(StepExperimentError::Kind::kNoResponse,
                              at + ": its time constant, " + Num(tau, 4) + " s, is under " + Num(kMinFitTicks, 0) +
                                  " ticks, no first-order shaft (at the speed's limit? choose a smaller op_command)");
  if (!(tau < kMaxFitWindowShare * response_s))
    throw StepExperimentError(StepExperimentError::Kind::kNoResponse,
                              at + ": its time constant, " + Num(tau, 2) + " s, is over " +
                                  Num(100.0 * kMaxFitWindowShare, 0) + " % of the response's " + Num(response_s, 1) +
                                  " s: hold the step longer");
}

IdentifiedStep FitStepExperiment(const IdentLog& log, const StepExperiment& e, double ts, double speed_limit) {
  StepSearchOptions opt;
  opt.motor = e.motor;
  opt.direction = e.direction;
  opt.min_hold = 0.5 * std::min(e.settle_time, e.response_time);
  opt.max_step = std::abs(e.step) * 1.01 + 1e-9;
  for (const IdentifiedStep& s : IdentifySteps(log, opt)) {
    if (std::abs(s.t_step - e.t_step()) >= 2 * ts) continue;
    CheckIdentifiedStep(s, e.response_time, ts, speed_limit,
                        "step experiment " + e.name() + ": the step from " + Num(e.u0(), 2) + " V");
    return s;
  }
  throw StepExperimentError(StepExperimentError::Kind::kStalled,
                            "step experiment " + e.name() + ": the speed did not settle at a moving operating point " +
                                "at " + Num(e.u0(), 2) + " V (inside the dead zone?): choose a larger op_command");
}

std::vector<double> StaticExperiment::commands() const {
  if (!(command_step > 0) || !(command_max > 0)) throw std::invalid_argument("static experiment: bad sweep");
  const long n = std::lround(command_max / command_step);
  std::vector<double> c;
  for (long i = -n; i <= n; ++i) c.push_back(static_cast<double>(i) * command_step);
  return c;
}

Scenario StaticExperimentScenario(const StaticExperiment& e) {
  std::vector<Segment> segments;
  double t = 0;
  for (const double c : e.commands()) {
    segments.push_back(Hold(t, 0.0));
    segments.push_back(Hold(t + e.rest_time, c));
    segments.push_back(Hold(t + e.rest_time + e.settle_time, c < 0 ? -e.kick_command : e.kick_command));
    segments.push_back(Hold(t + e.rest_time + e.settle_time + e.kick_time, c));
    t += e.point_time();
  }
  return OneMotorScenario("static_motor" + std::to_string(e.motor), e.motor, std::move(segments), t);
}

StaticCharacteristic ReadStaticCharacteristic(const IdentLog& log, const StaticExperiment& e) {
  StaticCharacteristic sc;
  sc.motor = e.motor;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  sc.breakaway_positive = sc.breakaway_negative = sc.hold_positive = sc.hold_negative = nan;
  sc.max_speed = -std::numeric_limits<double>::infinity();
  sc.min_speed = std::numeric_limits<double>::infinity();
  double t = 0;
  for (const double c : e.commands()) {
    StaticPoint p;
    p.command = c;
    const double rest_end = t + e.rest_time + e.settle_time;
    p.speed_from_rest = MeanSpeed(log, rest_end - e.average_time, rest_end);
    p.speed_from_motion = MeanSpeed(log, t + e.point_time() - e.average_time, t + e.point_time());
    sc.points.push_back(p);
    sc.max_speed = std::max({sc.max_speed, p.speed_from_rest, p.speed_from_motion});
    sc.min_speed = std::min({sc.min_speed, p.speed_from_rest, p.speed_from_motion});
    t += e.point_time();
  }
  // The smallest |u| of each sign that moves the shaft: from rest (breakaway), from motion (hold).
  for (const StaticPoint& p : sc.points) {
    const double a = std::abs(p.command);
    auto first = [&](double& slot, double speed) {
      if (std::abs(speed) > sc.moving_speed && (std::isnan(slot) || a < slot)) slot = a;
    };
    if (p.command > 0) {
      first(sc.breakaway_positive, p.speed_from_rest);
      first(sc.hold_positive, p.speed_from_motion);
    } else if (p.command < 0) {
      first(sc.breakaway_negative, p.speed_from_rest);
      first(sc.hold_negative, p.speed_from_motion);
    }
  }
  return sc;
}

}  // namespace rigmpc
