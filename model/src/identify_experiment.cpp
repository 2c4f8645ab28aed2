#include "rigmpc/model/identify_experiment.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace rigmpc {
namespace {

// Drives one motor tick by tick and logs every fresh sample.
class Driver {
 public:
  Driver(Plant& plant, double ts, int motor, IdentLog* log) : plant_(plant), ts_(ts), motor_(motor), log_(log) {
    if (!(ts > 0)) throw std::invalid_argument("identification: ts must be > 0");
    if (motor != 1 && motor != 2) throw std::invalid_argument("identification: motor must be 1 or 2");
  }

  // One tick with command u; returns the speed measured at its start (NaN if none).
  double Tick(double u) {
    const PlantSample s = plant_.Read(k_);
    const double t = static_cast<double>(k_) * ts_;
    const double y = s.status == SampleStatus::kFresh ? s.m.speed : std::numeric_limits<double>::quiet_NaN();
    const double u1 = motor_ == 1 ? u : 0.0;
    const double u2 = motor_ == 2 ? u : 0.0;
    if (log_ && std::isfinite(y)) log_->Push(t, u1, u2, y);
    plant_.Write(k_, RigCommand{u1, u2, 0.0, true});
    ++k_;
    return y;
  }
  long Ticks(double seconds) const { return std::max(1L, std::lround(seconds / ts_)); }
  // Holds u for `seconds`; returns the mean speed over the last `average` seconds.
  double Hold(double u, double seconds, double average = 0.0) {
    const long n = Ticks(seconds);
    const long m = average > 0 ? std::min(n, Ticks(average)) : 0;
    double sum = 0;
    long count = 0;
    for (long i = 0; i < n; ++i) {
      const double y = Tick(u);
      if (i >= n - m && std::isfinite(y)) {
        sum += y;
        ++count;
      }
    }
    return count > 0 ? sum / static_cast<double>(count) : std::numeric_limits<double>::quiet_NaN();
  }
  // Zero command until |y| stays below `speed` for `hold` seconds, at most `timeout`.
  void Rest(double speed, double hold, double timeout) {
    const long n_hold = Ticks(hold);
    long quiet = 0;
    for (long i = 0; i < Ticks(timeout) && quiet < n_hold; ++i) {
      const double y = Tick(0.0);
      quiet = std::isfinite(y) && std::abs(y) < speed ? quiet + 1 : 0;
    }
  }

 private:
  Plant& plant_;
  double ts_;
  int motor_;
  IdentLog* log_;
  long k_{0};
};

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

IdentLog RunStepExperiment(Plant& plant, double ts, const StepExperiment& e) {
  if (e.direction != 1 && e.direction != -1) throw std::invalid_argument("step experiment: direction must be +1 or -1");
  IdentLog log;
  Driver d(plant, ts, e.motor, &log);
  d.Hold(e.direction * e.saturate_command, e.saturate_time);
  d.Hold(e.u0(), e.settle_time);
  d.Hold(e.u1(), e.response_time);
  return log;
}

IdentifiedStep IdentifyStep(Plant& plant, double ts, const StepExperiment& e, IdentLog* log_out) {
  IdentLog log = RunStepExperiment(plant, ts, e);
  StepSearchOptions opt;
  opt.motor = e.motor;
  opt.direction = e.direction;
  opt.min_hold = 0.5 * std::min(e.settle_time, e.response_time);
  opt.max_step = std::abs(e.step) * 1.01 + 1e-9;
  const double t_step = e.saturate_time + e.settle_time;
  const auto steps = IdentifySteps(log, opt);
  if (log_out) *log_out = log;
  for (const IdentifiedStep& s : steps)
    if (std::abs(s.t_step - t_step) < 2 * ts) return s;
  throw std::runtime_error("step experiment " + e.name() + ": the speed did not settle at a moving operating point " +
                           "at " + std::to_string(e.u0()) + " V (inside the dead zone?)");
}

StaticCharacteristic RunStaticExperiment(Plant& plant, double ts, const StaticExperiment& e) {
  if (!(e.command_step > 0) || !(e.command_max > 0)) throw std::invalid_argument("static experiment: bad sweep");
  Driver d(plant, ts, e.motor, nullptr);
  StaticCharacteristic sc;
  sc.motor = e.motor;
  const long n = std::lround(e.command_max / e.command_step);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  sc.breakaway_positive = sc.breakaway_negative = sc.hold_positive = sc.hold_negative = nan;
  sc.max_speed = -std::numeric_limits<double>::infinity();
  sc.min_speed = std::numeric_limits<double>::infinity();
  for (long i = -n; i <= n; ++i) {
    StaticPoint p;
    p.command = static_cast<double>(i) * e.command_step;
    d.Rest(e.rest_speed, e.rest_hold, e.rest_timeout);
    p.speed_from_rest = d.Hold(p.command, e.settle_time, e.average_time);
    d.Hold(p.command < 0 ? -e.kick_command : e.kick_command, e.kick_time);
    p.speed_from_motion = d.Hold(p.command, e.settle_time, e.average_time);
    sc.points.push_back(p);
    sc.max_speed = std::max({sc.max_speed, p.speed_from_rest, p.speed_from_motion});
    sc.min_speed = std::min({sc.min_speed, p.speed_from_rest, p.speed_from_motion});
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
