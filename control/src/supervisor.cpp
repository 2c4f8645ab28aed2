#include "rigmpc/control/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>

namespace rigmpc {

const char* ToString(StopReason r) noexcept {
  switch (r) {
    case StopReason::kNone: return "none";
    case StopReason::kScenarioEnd: return "scenario end";
    case StopReason::kMeasurementLost: return "measurement lost";
    case StopReason::kOverspeed: return "overspeed";
    case StopReason::kSensorFault: return "sensor fault";
    case StopReason::kControllerFault: return "controller fault";
    case StopReason::kSignal: return "signal";
    case StopReason::kRigFault: return "rig fault";
    case StopReason::kTrackingError: return "tracking error";
  }
  return "?";
}

SupervisorConfig ParseSupervisorConfig(const YamlNode& n) {
  n.CheckKeys({"bridge_ticks", "overspeed", "max_sample_speed", "ramp_rate", "stuck_ticks", "overspeed_ticks",
               "tracking_error_limit", "tracking_error_time"});
  SupervisorConfig c;
  c.bridge_ticks = static_cast<int>(ReadInRange(n, "bridge_ticks", 0, 1000));
  c.overspeed = ReadPositive(n, "overspeed");
  c.max_sample_speed = ReadPositive(n, "max_sample_speed");
  c.ramp_rate = ReadPositive(n, "ramp_rate");
  c.stuck_ticks = static_cast<int>(ReadInRange(n, "stuck_ticks", 0, 100000, c.stuck_ticks));
  c.overspeed_ticks = static_cast<int>(ReadInRange(n, "overspeed_ticks", 1, 100, c.overspeed_ticks));
  c.tracking_error_limit = ReadInRange(n, "tracking_error_limit", 0.0, 100.0, c.tracking_error_limit);
  c.tracking_error_time = ReadInRange(n, "tracking_error_time", 0.0, 60.0, c.tracking_error_time);
  if (c.tracking_error_limit > 0 && !(c.tracking_error_time > 0))
    n["tracking_error_time"].Fail("must be > 0 while tracking_error_limit is on");
  return c;
}

Supervisor::Supervisor(const SupervisorConfig& config, const ControlLimits& limits, double ts)
    : cfg_(config), limits_(limits), ts_(ts) {
  if (!(ts > 0)) throw std::invalid_argument("Supervisor: ts must be > 0");
  for (int i = 0; i < 2; ++i)
    if (!(limits.u_min[i] < limits.u_max[i]))
      throw std::invalid_argument("Supervisor: command limits must satisfy min < max");
}

void Supervisor::Reset() noexcept {
  state_ = SupervisorState::kRunning;
  reason_ = StopReason::kNone;
  consecutive_bad_ = 0;
  repeats_ = 0;
  last_speed_ = 0.0;
  overspeed_run_ = 0;
  off_track_since_ = -1;
  t_ = 0;
  detail_[0] = '\0';
  bad_samples_ = 0;
  clamped_ = 0;
}

bool Supervisor::AcceptSample(const PlantSample& s) noexcept {
  t_ = s.m.t;
  const bool ok = s.status == SampleStatus::kFresh && std::isfinite(s.m.speed) &&
                  std::abs(s.m.speed) <= cfg_.max_sample_speed;
  if (ok) {
    consecutive_bad_ = 0;
    if (state_ == SupervisorState::kBridging) state_ = SupervisorState::kRunning;
    overspeed_run_ = std::abs(s.m.speed) > cfg_.overspeed ? overspeed_run_ + 1 : 0;
    if (overspeed_run_ >= cfg_.overspeed_ticks)
      RequestStop(StopReason::kOverspeed, "|speed| %.3f V > %.3g V for %d samples in a row", std::abs(s.m.speed),
                  cfg_.overspeed, overspeed_run_);
    repeats_ = s.m.speed == last_speed_ ? repeats_ + 1 : 0;
    last_speed_ = s.m.speed;
    if (cfg_.stuck_ticks > 0 && repeats_ + 1 >= cfg_.stuck_ticks) {
      RequestStop(StopReason::kSensorFault, "the tachometer repeats %.3f V for %d samples: stuck", s.m.speed,
                  repeats_ + 1);
      return false;
    }
    return true;
  }
  ++bad_samples_;
  ++consecutive_bad_;
  if (consecutive_bad_ > cfg_.bridge_ticks) {
    const char* what = s.status == SampleStatus::kMissing ? "missing" : "invalid (NaN, out of range or bad frame)";
    RequestStop(StopReason::kMeasurementLost, "%d samples in a row %s (bridge_ticks %d)", consecutive_bad_, what,
                cfg_.bridge_ticks);
  } else if (state_ == SupervisorState::kRunning) {
    state_ = SupervisorState::kBridging;
  }
  return false;
}

void Supervisor::CheckTracking(double t, double r, double y_hat) noexcept {
  if (!(cfg_.tracking_error_limit > 0)) return;
  const double e = std::abs(r - y_hat);
  if (!(e > cfg_.tracking_error_limit)) {  // NaN never starts the clock: the sensor checks own that
    off_track_since_ = -1;
    return;
  }
  if (off_track_since_ < 0) off_track_since_ = t;
  if (t - off_track_since_ >= cfg_.tracking_error_time - 1e-9)
    RequestStop(StopReason::kTrackingError,
                "|r - y_hat| = |%.3f - %.3f| V > %.3g V for %.2f s (stalled or blocked shaft, dead drive?)", r,
                y_hat, cfg_.tracking_error_limit, t - off_track_since_);
}

void Supervisor::LimitCommand(ControlOutput& out) noexcept {
  if (out.status == ControlStatus::kFault || !std::isfinite(out.u[0]) || !std::isfinite(out.u[1])) {
    const bool finite = std::isfinite(out.u[0]) && std::isfinite(out.u[1]);
    out.u[0] = out.u[1] = 0.0;
    RequestStop(StopReason::kControllerFault, "%s", finite ? "the controller reported a fault" : "a non-finite command");
    return;
  }
  for (int i = 0; i < 2; ++i) {
    const double c = std::clamp(out.u[i], limits_.u_min[i], limits_.u_max[i]);
    if (c != out.u[i]) ++clamped_;
    out.u[i] = c;
  }
}

void Supervisor::RequestStop(StopReason reason) noexcept {
  if (stopping()) return;
  state_ = SupervisorState::kStopping;
  reason_ = reason;
}

void Supervisor::RequestStop(StopReason reason, const char* detail_format, ...) noexcept {
  if (stopping()) return;
  RequestStop(reason);
  char text[sizeof detail_ - 24];
  va_list args;
  va_start(args, detail_format);
  std::vsnprintf(text, sizeof text, detail_format, args);
  va_end(args);
  std::snprintf(detail_, sizeof detail_, "t = %.3f s: %s", t_, text);
}

RigCommand Supervisor::StopCommand(const RigCommand& previous) noexcept {
  const double step = cfg_.ramp_rate * ts_;
  RigCommand c = previous;
  auto toward_zero = [step](double u) {
    if (!std::isfinite(u)) return 0.0;
    return u > 0 ? std::max(u - step, 0.0) : std::min(u + step, 0.0);
  };
  c.u1 = toward_zero(previous.u1);
  c.u2 = toward_zero(previous.u2);
  c.enable = true;
  if (c.u1 == 0.0 && c.u2 == 0.0) {
    c.enable = false;
    state_ = SupervisorState::kStopped;
  }
  return c;
}

}  // namespace rigmpc
