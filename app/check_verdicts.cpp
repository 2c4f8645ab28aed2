#include "check_verdicts.hpp"

#include <cmath>
#include <cstdio>

namespace rigmpc::app {

std::string Fmt(const char* format, double a, double b, double c, double d) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}

std::string NodeId(int id) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%02X", id);
  return buf;
}

namespace {

int Sign(double v, double dead) { return v > dead ? 1 : (v < -dead ? -1 : 0); }

}  // namespace

double Slope(std::span<const CheckSample> s) {
  double n = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (const CheckSample& c : s)
    if (c.fresh) {
      n += 1;
      st += c.t;
      sy += c.y;
      stt += c.t * c.t;
      sty += c.t * c.y;
    }
  const double den = n * stt - st * st;
  return n >= 4 && den > 0 ? (n * sty - st * sy) / den : NAN;
}

Motion MotionOf(std::span<const CheckSample> s, double ts) {
  Motion m;
  for (const CheckSample& c : s)
    if (c.fresh) {
      if (std::abs(c.y) > std::abs(m.peak)) m.peak = c.y;
      m.integral += c.y * ts;
    }
  if (!s.empty()) {
    m.dpos1 = s.back().pos1 - s.front().pos1;
    m.dpos2 = s.back().pos2 - s.front().pos2;
  }
  return m;
}

Row JudgePulse(const std::string& name, int motor, int direction, double pulse, double pulse_time, const Motion& m,
               const PositionFusionConfig& pos) {
  constexpr double kMoving = 0.3;      // [V] of tachometer
  constexpr long kCounts = 20;         // counts of a counter that moved
  const int tach = Sign(m.peak, kMoving);
  const int c1 = m.dpos1 > kCounts ? 1 : (m.dpos1 < -kCounts ? -1 : 0);
  const int c2 = m.dpos2 > kCounts ? 1 : (m.dpos2 < -kCounts ? -1 : 0);
  const int s1 = c1 * static_cast<int>(pos.signs[0]);
  const int s2 = c2 * static_cast<int>(pos.signs[1]);
  Row r{name, Verdict::kFail,
        Fmt("u%.0f %+.2f V for %.2f s: y %+.2f V, ", motor, direction * pulse, pulse_time, m.peak) +
            Fmt("pos1 %+.0f, pos2 %+.0f counts", static_cast<double>(m.dpos1), static_cast<double>(m.dpos2))};
  auto fail = [&](const std::string& why) {
    r.seen += ": " + why;
    return r;
  };
  if (tach == 0 && s1 == 0 && s2 == 0)
    return fail(Fmt("no motion: motor %.0f dead, not connected or not powered", motor));
  // The shaft's direction: the counters when they agree, the tachometer's otherwise.
  const int shaft = s1 != 0 && s1 == s2 ? s1 : (s1 == 0 ? s2 : (s2 == 0 ? s1 : tach));
  if (shaft == -direction)
    return fail(Fmt("motor %.0f turns the shaft against its command: its polarity is reversed", motor));
  if (tach == 0) return fail("the counters moved, the tachometer did not: no tachometer signal");
  if (tach != shaft) return fail("the tachometer reads against the shaft's direction: tachometer reversed");
  for (int i = 0; i < 2; ++i) {
    const int s = i == 0 ? s1 : s2;
    const long d = i == 0 ? m.dpos1 : m.dpos2;
    const double per_vs = std::abs(static_cast<double>(d) / m.integral);
    if (s == 0) return fail(Fmt("position counter %.0f did not move: no signal", i + 1));
    if (s != shaft)
      return fail(Fmt("position counter %.0f counts against the configured sign %+.0f (estimator.position.signs)",
                      i + 1, pos.signs[static_cast<std::size_t>(i)]));
    if (std::abs(per_vs / pos.counts_per_volt_second - 1.0) > 0.3)
      return fail(Fmt("position counter %.0f: %.0f counts per V s, the config says %.0f "
                      "(estimator.position.counts_per_volt_second)",
                      i + 1, per_vs, pos.counts_per_volt_second));
  }
  r.verdict = Verdict::kPass;
  r.seen += Fmt(" (%.0f, %.0f counts per V s)", std::abs(static_cast<double>(m.dpos1) / m.integral),
                std::abs(static_cast<double>(m.dpos2) / m.integral));
  return r;
}

}  // namespace rigmpc::app
