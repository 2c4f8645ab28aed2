#include "rigmpc/control/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>
#include <string>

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
    case StopReason::kStall: return "stall";
    case StopReason::kOperator: return "operator stop";
  }
  return "?";
}

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A required key in (0, hi]; `why` says what the bound is.
double ReadPositiveAtMost(const YamlNode& n, const std::string& key, double hi, const std::string& why) {
  const YamlNode node = n[key];
  const double v = node.AsDouble();
  if (!(v > 0 && v <= hi)) node.Fail("must be in (0, " + Num(hi) + "] (" + why + "), got " + Num(v));
  return v;
}

}  // namespace

SupervisorConfig ParseSupervisorConfig(const YamlNode& n) {
  n.CheckKeys({"bridge_ticks", "overspeed", "max_sample_speed", "ramp_rate", "max_stop_time", "stuck_ticks",
               "overspeed_ticks", "tracking_error_limit", "tracking_error_time", "stall_command", "stall_speed",
               "stall_time"});
  SupervisorConfig c;
  c.bridge_ticks = static_cast<int>(ReadInRange(n, "bridge_ticks", 0, 1000));
  c.max_sample_speed = ReadPositiveAtMost(n, "max_sample_speed", kTachometerRange, "the tachometer's range");
  c.overspeed = ReadPositiveAtMost(n, "overspeed", c.max_sample_speed,
                                   "max_sample_speed: a faster sample is invalid, not an overspeed");
  c.max_stop_time = ReadInRange(n, "max_stop_time", 0.001, kMaxStopTime, c.max_stop_time);
  c.ramp_rate = n["ramp_rate"].AsDouble();
  if (!(c.ramp_rate * c.max_stop_time >= kDriveRating))
    n["ramp_rate"].Fail("must be at least " + Num(kDriveRating / c.max_stop_time) + " V/s, so that a safe stop from " +
                        Num(kDriveRating) + " V ends within max_stop_time " + Num(c.max_stop_time) + " s; got " +
                        Num(c.ramp_rate));
  c.stuck_ticks = static_cast<int>(ReadInRange(n, "stuck_ticks", 0, 100000, c.stuck_ticks));
  c.overspeed_ticks = static_cast<int>(ReadInRange(n, "overspeed_ticks", 1, 100, c.overspeed_ticks));
  c.tracking_error_limit = ReadInRange(n, "tracking_error_limit", 0.0, 100.0, c.tracking_error_limit);
  c.tracking_error_time = ReadInRange(n, "tracking_error_time", 0.0, 60.0, c.tracking_error_time);
  if (c.tracking_error_limit > 0 && !(c.tracking_error_time > 0))
    n["tracking_error_time"].Fail("must be > 0 while tracking_error_limit is on");
  if (n.Has("stall_command"))
    c.stall_command = ReadPositiveAtMost(n, "stall_command", kDriveRating, "the drive rating");
  c.stall_speed = ReadInRange(n, "stall_speed", 0.0, kSpeedLimit, c.stall_speed);
  c.stall_time = ReadInRange(n, "stall_time", 0.0, 60.0, c.stall_time);
  return c;
}

Supervisor::Supervisor(const SupervisorConfig& config, const ControlLimits& limits, double ts)
    : cfg_(config), limits_(limits), ts_(ts) {
  if (!(ts > 0)) throw std::invalid_argument("Supervisor: ts must be > 0");
  for (int i = 0; i < 2; ++i) {
    limits_.u_min[i] = std::max(limits_.u_min[i], -kDriveRating);
    limits_.u_max[i] = std::min(limits_.u_max[i], kDriveRating);
    if (!(limits_.u_min[i] < limits_.u_max[i]))
      throw std::invalid_argument("Supervisor: command limits must satisfy min < max");
  }
  const double stop_time = std::clamp(std::isfinite(cfg_.max_stop_time) ? cfg_.max_stop_time : kMaxStopTime, ts,
                                      kMaxStopTime);
  const double rate = std::max(std::isfinite(cfg_.ramp_rate) ? cfg_.ramp_rate : 0.0, kDriveRating / stop_time);
  ramp_step_ = rate * ts;
  stop_tick_limit_ = std::max(1L, std::lround(std::ceil(stop_time / ts - 1e-9)));
}

void Supervisor::Reset() noexcept {
  state_ = SupervisorState::kRunning;
  reason_ = StopReason::kNone;
  consecutive_bad_ = 0;
  repeats_ = 0;
  last_speed_ = 0.0;
  overspeed_run_ = 0;
  off_track_since_ = -1;
  stalled_since_ = -1;
  stop_ticks_ = 0;
  end_now_ = false;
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
    overspeed_run_ = std::abs(s.m.speed) >= cfg_.overspeed ? overspeed_run_ + 1 : 0;
    if (overspeed_run_ >= cfg_.overspeed_ticks)
      RequestStop(StopReason::kOverspeed, "|speed| %.3f V >= %.3g V for %d samples in a row", std::abs(s.m.speed),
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
  if (!(e >= cfg_.tracking_error_limit)) {  // NaN never starts the clock: the sensor checks own that
    off_track_since_ = -1;
    return;
  }
  if (off_track_since_ < 0) off_track_since_ = t;
  if (t - off_track_since_ >= cfg_.tracking_error_time - 1e-9)
    RequestStop(StopReason::kTrackingError,
                "|r - y_hat| = |%.3f - %.3f| V >= %.3g V for %.2f s (stalled or blocked shaft, dead drive?)", r,
                y_hat, cfg_.tracking_error_limit, t - off_track_since_);
}

void Supervisor::CheckStall(double t, const RigCommand& applied, double y_hat) noexcept {
  if (!(cfg_.stall_time > 0)) return;
  const double u = std::max(std::abs(applied.u1), std::abs(applied.u2));
  const bool stalled = applied.enable && u >= cfg_.stall_command && std::abs(y_hat) <= cfg_.stall_speed;
  if (!stalled) {  // a NaN estimate never starts the clock either
    stalled_since_ = -1;
    return;
  }
  if (stalled_since_ < 0) stalled_since_ = t;
  if (t - stalled_since_ >= cfg_.stall_time - 1e-9)
    RequestStop(StopReason::kStall, "|u| %.3f V >= %.3g V with |y_hat| %.3f V <= %.3g V for %.2f s (held shaft?)",
                u, cfg_.stall_command, std::abs(y_hat), cfg_.stall_speed, t - stalled_since_);
}

void Supervisor::LimitCommand(ControlOutput& out) noexcept {
  if (out.status == ControlStatus::kFault || !std::isfinite(out.u[0]) || !std::isfinite(out.u[1])) {
    const bool finite = std::isfinite(out.u[0]) && std::isfinite(out.u[1]);
    out.u[0] = out.u[1] = 0.0;
    RequestStop(StopReason::kControllerFault, "%s", finite ? "the controller reported a fault" : "a non-finite command");
    return;
  }
  for (int i = 0; i < 2; ++i) {
    const double c = std::clamp(out.u[i], limits_.u_min[i], limits_.u_max[i]);  // within the drive rating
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
  ++stop_ticks_;
  const double step = ramp_step_;
  RigCommand c = previous;
  auto toward_zero = [step](double u) {
    if (!std::isfinite(u)) return 0.0;
    return u > 0 ? std::max(u - step, 0.0) : std::min(u + step, 0.0);
  };
  c.u1 = toward_zero(previous.u1);
  c.u2 = toward_zero(previous.u2);
  c.enable = true;
  if (end_now_ || stop_ticks_ >= stop_tick_limit_) c.u1 = c.u2 = 0.0;
  if (c.u1 == 0.0 && c.u2 == 0.0) {
    c.enable = false;
    state_ = SupervisorState::kStopped;
  }
  return c;
}

void Supervisor::EndStopNow() noexcept {
  if (stopping()) end_now_ = true;
}

}  // namespace rigmpc
