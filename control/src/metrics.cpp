#include "rigmpc/control/metrics.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace rigmpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kEps = 1e-9;

void CheckSizes(std::span<const double> t, std::span<const double> y) {
  if (t.size() != y.size()) throw std::invalid_argument("metrics: t and y must have the same length");
}

// The index of the segment in force at t (the last one starting at or before t).
std::size_t SegmentAt(const Profile& p, double t) {
  const auto& s = p.segments();
  const auto it = std::upper_bound(s.begin(), s.end(), t + kEps, [](double tt, const Segment& g) { return tt < g.t; });
  return it == s.begin() ? 0 : static_cast<std::size_t>(it - s.begin() - 1);
}

}  // namespace

std::vector<ScenarioEvent> DetectEvents(const Scenario& sc) {
  std::vector<ScenarioEvent> events;
  const auto& ref = sc.reference.segments();
  const auto& brk = sc.brake.segments();
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const Segment& s = ref[i];
    if (s.kind == Segment::Kind::kSine) {
      ScenarioEvent e;
      e.kind = ScenarioEvent::Kind::kSine;
      e.t = s.t;
      e.offset = s.offset;
      e.amplitude = s.amplitude;
      e.freq_hz = s.freq_hz;
      events.push_back(e);
    } else if (i > 0 && s.kind == Segment::Kind::kHold && ref[i - 1].kind != Segment::Kind::kSine &&
               std::abs(s.value - s.start_value) > kEps) {
      ScenarioEvent e;
      e.kind = ScenarioEvent::Kind::kStep;
      e.t = s.t;
      e.from = s.start_value;
      e.to = s.value;
      events.push_back(e);
    }
  }
  for (std::size_t i = 1; i < brk.size(); ++i) {
    const Segment& s = brk[i];
    const bool step = s.kind == Segment::Kind::kHold && std::abs(s.value - s.start_value) > kEps;
    const bool ramp = s.kind == Segment::Kind::kRamp && std::abs(s.value - s.start_value) > kEps;
    if (!step && !ramp) continue;
    ScenarioEvent e;
    e.kind = ScenarioEvent::Kind::kBrake;
    e.t = s.t;
    e.from = s.start_value;
    e.to = s.value;
    e.ramp = ramp;
    e.r = sc.reference.Value(s.t);
    events.push_back(e);
  }
  // Each window ends at the next change of the reference or the brake.
  std::vector<double> changes{sc.duration};
  for (const Segment& s : ref) changes.push_back(s.t);
  for (const Segment& s : brk) changes.push_back(s.t);
  std::sort(changes.begin(), changes.end());
  for (ScenarioEvent& e : events) {
    const auto it = std::upper_bound(changes.begin(), changes.end(), e.t + kEps);
    e.t_end = it == changes.end() ? sc.duration : std::min(*it, sc.duration);
  }
  std::stable_sort(events.begin(), events.end(), [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.t < b.t; });
  return events;
}

std::vector<double> Smooth(std::span<const double> y, int window) {
  if (window < 1 || window % 2 == 0) throw std::invalid_argument("Smooth: window must be odd and >= 1");
  const long half = window / 2;
  const long n = static_cast<long>(y.size());
  std::vector<double> out(y.size(), kNaN);
  for (long i = 0; i < n; ++i) {
    double sum = 0.0;
    int count = 0;
    for (long j = std::max(0L, i - half); j <= std::min(n - 1, i + half); ++j)
      if (std::isfinite(y[static_cast<std::size_t>(j)])) {
        sum += y[static_cast<std::size_t>(j)];
        ++count;
      }
    if (count > 0) out[static_cast<std::size_t>(i)] = sum / count;
  }
  return out;
}

double SettlingTime(std::span<const double> t, std::span<const double> y, std::span<const double> r, double t0,
                    double t_end, double tol, double hold_s) {
  CheckSizes(t, y);
  CheckSizes(t, r);
  long first = -1, last = -1, last_out = -1;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < t0 - kEps || t[i] >= t_end - kEps) continue;
    if (first < 0) first = static_cast<long>(i);
    last = static_cast<long>(i);
    if (std::isfinite(y[i]) && std::abs(y[i] - r[i]) > tol) last_out = static_cast<long>(i);
  }
  if (first < 0) return kNaN;
  if (last_out < 0) return 0.0;
  if (last_out == last) return kNaN;
  const double t_in = t[static_cast<std::size_t>(last_out + 1)];
  if (t_end - t_in < hold_s - kEps) return kNaN;
  return t_in - t0;
}

double OvershootPct(std::span<const double> t, std::span<const double> y, double t0, double t_end, double from,
                    double to) {
  CheckSizes(t, y);
  const double step = to - from;
  if (std::abs(step) < kEps) return kNaN;
  const double dir = step > 0 ? 1.0 : -1.0;
  double peak = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 - kEps && t[i] < t_end - kEps && std::isfinite(y[i])) peak = std::max(peak, dir * (y[i] - to));
  return 100.0 * peak / std::abs(step);
}

SinusoidFit FitSinusoid(std::span<const double> t, std::span<const double> x, double freq_hz, double t0, double t1) {
  CheckSizes(t, x);
  const double w = 2.0 * std::numbers::pi * freq_hz;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < t0 - kEps || t[i] >= t1 - kEps || !std::isfinite(x[i])) continue;
    const double tr = t[i] - t0;
    const Eigen::Vector3d phi(1.0, std::sin(w * tr), std::cos(w * tr));
    A.noalias() += phi * phi.transpose();
    b.noalias() += phi * x[i];
    ++n;
  }
  SinusoidFit f;
  if (n < 4) return f;
  const Eigen::Vector3d c = A.ldlt().solve(b);
  f.offset = c(0);
  f.amplitude = std::hypot(c(1), c(2));
  f.phase_rad = std::atan2(c(2), c(1));
  f.ok = std::isfinite(f.amplitude);
  return f;
}

void GainPhase(const SinusoidFit& y, const SinusoidFit& r, double& gain_db, double& phase_deg) {
  if (!y.ok || !r.ok || !(r.amplitude > 0)) {
    gain_db = phase_deg = kNaN;
    return;
  }
  gain_db = 20.0 * std::log10(y.amplitude / r.amplitude);
  double d = (y.phase_rad - r.phase_rad) * 180.0 / std::numbers::pi;
  while (d > 180.0) d -= 360.0;
  while (d <= -180.0) d += 360.0;
  phase_deg = d;
}

RunMetrics ComputeMetrics(std::span<const TickRecord> records, const Scenario& sc, const MetricsOptions& o) {
  std::vector<double> t, y, y_true, r, u1, u2;
  bool truth = !records.empty();
  for (const TickRecord& rec : records) {
    if (rec.t >= sc.duration - kEps) break;  // the safe-stop ramp after the scenario
    t.push_back(rec.t);
    y.push_back(rec.y);
    y_true.push_back(rec.y_true);
    truth = truth && std::isfinite(rec.y_true);
    r.push_back(rec.r);
    u1.push_back(rec.u1);
    u2.push_back(rec.u2);
  }
  const std::vector<double> ys = Smooth(y, o.smoothing_ticks);
  // The response whose peak is the overshoot: the plant's own speed where the emulator knows it, as
  // it is (it has no noise to smooth, and a smoothing would hide a ringing landing), else the
  // smoothed measurement (whose noise peaks then count too).
  const std::span<const double> y_peak = truth ? std::span<const double>(y_true) : std::span<const double>(ys);
  // The next reference change after t (the scenario's end if none).
  auto next_reference_change = [&](double tt) {
    for (const Segment& seg : sc.reference.segments())
      if (seg.t > tt + kEps) return seg.t;
    return std::numeric_limits<double>::infinity();
  };
  RunMetrics m;
  for (ScenarioEvent e : DetectEvents(sc)) {
    if (std::abs(next_reference_change(e.t) - e.t_end) < kEps) e.t_end -= o.preview_s;
    switch (e.kind) {
      case ScenarioEvent::Kind::kStep: {
        StepMetric s;
        s.t = e.t;
        s.from = e.from;
        s.to = e.to;
        const double tol = std::max(o.step_rel_tol * std::abs(e.to - e.from), o.abs_tol);
        s.settling_s = SettlingTime(t, ys, r, e.t, e.t_end, tol, o.settle_hold_s);
        s.overshoot_pct = OvershootPct(t, y_peak, e.t, e.t_end, e.from, e.to);
        s.bound_s = o.step_bound ? o.step_bound(e.from, e.to, sc.brake.Value(e.t), tol) : kNaN;
        s.settling_ratio = s.settling_s / s.bound_s;
        m.steps.push_back(s);
        break;
      }
      case ScenarioEvent::Kind::kBrake: {
        BrakeMetric b;
        b.t = e.t;
        b.from = e.from;
        b.to = e.to;
        b.r = e.r;
        b.ramp = e.ramp;
        const double tol = std::max(o.brake_rel_tol * std::abs(e.r), o.abs_tol);
        b.recovery_s = SettlingTime(t, ys, r, e.t, e.t_end, tol, o.settle_hold_s);
        b.peak_dev = 0.0;
        for (std::size_t i = 0; i < t.size(); ++i)
          if (t[i] >= e.t - kEps && t[i] < e.t_end - kEps && std::isfinite(ys[i]))
            b.peak_dev = std::max(b.peak_dev, std::abs(ys[i] - r[i]));
        m.brakes.push_back(b);
        break;
      }
      case ScenarioEvent::Kind::kSine: {
        SineMetric s;
        s.t = e.t;
        s.offset = e.offset;
        s.amplitude = e.amplitude;
        s.freq_hz = e.freq_hz;
        const double period = 1.0 / e.freq_hz;
        const double t0 = e.t + o.sine_transient_s;
        s.periods = static_cast<int>(std::floor((e.t_end - t0) / period + 1e-6));
        s.gain_db = s.phase_deg = kNaN;
        if (s.periods >= 1) {
          const double t1 = t0 + s.periods * period;
          GainPhase(FitSinusoid(t, y, e.freq_hz, t0, t1), FitSinusoid(t, r, e.freq_hz, t0, t1), s.gain_db,
                    s.phase_deg);
        } else {
          s.periods = 0;
        }
        m.sines.push_back(s);
        break;
      }
    }
  }

  // Steady windows: reference and brake both holding, steady_after_s past the last change.
  std::vector<char> steady(t.size(), 0);
  for (std::size_t i = 0; i < t.size(); ++i) {
    const Segment& rs = sc.reference.segments()[SegmentAt(sc.reference, t[i])];
    const Segment& bs = sc.brake.segments()[SegmentAt(sc.brake, t[i])];
    steady[i] = rs.kind == Segment::Kind::kHold && bs.kind == Segment::Kind::kHold &&
                t[i] >= std::max(rs.t, bs.t) + o.steady_after_s - kEps &&
                t[i] < next_reference_change(t[i]) - o.preview_s - kEps;
  }
  double se2 = 0.0, tv = 0.0, tv_all = 0.0, a1 = 0.0, a2 = 0.0, a1_all = 0.0, a2_all = 0.0, h1 = 0.0, h2 = 0.0;
  long n_err = 0, n_steady = 0, n_pairs = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    a1_all += std::abs(u1[i]);
    a2_all += std::abs(u2[i]);
    if (i > 0) tv_all += std::abs(u1[i] - u1[i - 1]) + std::abs(u2[i] - u2[i - 1]);
    if (!steady[i]) continue;
    ++n_steady;
    a1 += std::abs(u1[i]);
    a2 += std::abs(u2[i]);
    if (std::abs(u1[i]) < o.motor1_headroom) {
      h1 += std::abs(u1[i]);
      h2 += std::abs(u2[i]);
    }
    if (std::isfinite(y[i])) {
      se2 += (y[i] - r[i]) * (y[i] - r[i]);
      ++n_err;
    }
    if (i > 0 && steady[i - 1]) {
      tv += std::abs(u1[i] - u1[i - 1]) + std::abs(u2[i] - u2[i - 1]);
      ++n_pairs;
    }
  }
  m.steady_s = static_cast<double>(n_steady) * o.ts;
  m.rms_error_steady = n_err > 0 ? std::sqrt(se2 / static_cast<double>(n_err)) : kNaN;
  m.u_tv_per_s = n_pairs > 0 ? tv / (static_cast<double>(n_pairs) * o.ts) : kNaN;
  m.u_tv_per_s_overall = t.size() > 1 ? tv_all / (static_cast<double>(t.size() - 1) * o.ts) : kNaN;
  m.motor2_share_steady = n_steady > 0 ? (a1 + a2 > 0 ? a2 / (a1 + a2) : 0.0) : kNaN;
  m.motor2_share_headroom = n_steady > 0 ? (h1 + h2 > 0 ? h2 / (h1 + h2) : 0.0) : kNaN;
  m.motor2_share_overall = a1_all + a2_all > 0 ? a2_all / (a1_all + a2_all) : 0.0;
  return m;
}

}  // namespace rigmpc
