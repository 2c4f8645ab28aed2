#include "rigmpc/control/pi.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "rigmpc/model/linear_model.hpp"

namespace rigmpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

double Db(double gain) { return 20.0 * std::log10(gain); }

// Bisection on a function with a sign change in [a, b].
template <typename F>
double Bisect(F f, double a, double b) {
  double fa = f(a);
  for (int i = 0; i < 100 && b - a > 1e-12 * b; ++i) {
    const double m = 0.5 * (a + b);
    const double fm = f(m);
    if ((fm < 0) == (fa < 0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

void CheckLoop(const PiLoop& l) {
  if (!(l.A0 > 0 && l.tau > 0 && l.ts > 0 && l.Ti > 0))
    throw std::invalid_argument("PiLoop: A0, tau, ts and Ti must be > 0");
}

}  // namespace

const char* ToString(MotorSharing s) noexcept {
  switch (s) {
    case MotorSharing::kMotor1: return "motor1";
    case MotorSharing::kSplit: return "split";
    case MotorSharing::kOverflow: return "overflow";
  }
  return "?";
}

PiConfig ParsePiConfig(const YamlNode& n) {
  n.CheckKeys({"gain_margin_db", "report_kp", "sharing", "motor2_fraction", "tracking_ratio"});
  PiConfig c;
  // Below ~0.5 dB the loop is all but unstable; past 40 dB kp is uselessly small.
  c.gain_margin_db = ReadInRange(n, "gain_margin_db", 0.5, 40.0);
  c.report_kp = ReadPositive(n, "report_kp");
  const YamlNode sharing = n["sharing"];
  const std::string s = sharing.AsString();
  if (s == "motor1") c.sharing = MotorSharing::kMotor1;
  else if (s == "split") c.sharing = MotorSharing::kSplit;
  else if (s == "overflow") c.sharing = MotorSharing::kOverflow;
  else sharing.Fail("must be motor1, split or overflow, got '" + s + "'");
  c.motor2_fraction = ReadInRange(n, "motor2_fraction", 0.0, 1.0);
  c.tracking_ratio = ReadInRange(n, "tracking_ratio", 1e-3, 100.0);
  return c;
}

std::complex<double> PiOpenLoop(const PiLoop& l, double w) noexcept {
  const std::complex<double> z = std::polar(1.0, w * l.ts);
  const double p = std::exp(-l.ts / l.tau);
  const double h = l.ts / (2.0 * l.Ti);
  const std::complex<double> c = l.kp * (1.0 + h * (z + 1.0) / (z - 1.0));
  const std::complex<double> g = l.A0 * (1.0 - p) / (z - p);
  return c * g;
}

std::complex<double> PiClosedLoop(const PiLoop& l, double w) noexcept {
  const std::complex<double> L = PiOpenLoop(l, w);
  return L / (1.0 + L);
}

std::array<std::complex<double>, 2> PiClosedLoopPoles(const PiLoop& l) noexcept {
  const double p = std::exp(-l.ts / l.tau);
  const double h = l.ts / (2.0 * l.Ti);
  const double z0 = (1.0 - h) / (1.0 + h);
  const double K = l.kp * (1.0 + h) * l.A0 * (1.0 - p);
  // z^2 + (K - 1 - p) z + (p - K z0) = 0
  const double b = K - 1.0 - p;
  const double c = p - K * z0;
  const std::complex<double> disc = std::sqrt(std::complex<double>(b * b - 4.0 * c, 0.0));
  return {(-b + disc) / 2.0, (-b - disc) / 2.0};
}

GainMargin DiscreteGainMargin(const PiLoop& l, int points) {
  CheckLoop(l);
  if (points < 8) throw std::invalid_argument("DiscreteGainMargin: points must be >= 8");
  const double w_nyq = kPi / l.ts;
  GainMargin best{kInf, kInf, kNaN};
  auto consider = [&](double w) {
    const std::complex<double> L = PiOpenLoop(l, w);
    if (L.real() >= 0) return;  // a crossing of the positive real axis is not a phase crossover
    const double g = 1.0 / std::abs(L);
    if (g < best.gain) best = {g, Db(g), w};
  };
  auto im = [&](double w) { return PiOpenLoop(l, w).imag(); };
  // Interior crossings: sign changes of Im L. The last interval ends at Nyquist, where L is real
  // by symmetry; that end point is taken exactly below.
  double w_prev = w_nyq / points;
  double im_prev = im(w_prev);
  for (int i = 2; i < points; ++i) {
    const double w = w_nyq * i / points;
    const double v = im(w);
    if ((v < 0) != (im_prev < 0)) consider(Bisect(im, w_prev, w));
    w_prev = w;
    im_prev = v;
  }
  consider(w_nyq);
  return best;
}

GainMargin ContinuousDelayGainMargin(const PiLoop& l) {
  CheckLoop(l);
  // L(jw) = kp A0 (j w Ti + 1) / ((j w tau + 1) j w Ti) exp(-j w Ts / 2)
  auto phase = [&](double w) {
    return -std::atan(w * l.tau) + std::atan(w * l.Ti) - kPi / 2.0 - w * l.ts / 2.0;
  };
  auto gain = [&](double w) {
    return l.kp * l.A0 * std::hypot(w * l.Ti, 1.0) / (std::hypot(w * l.tau, 1.0) * w * l.Ti);
  };
  // The delay's phase grows without bound: scan a log grid for the first -180 deg crossing.
  double w_prev = 1e-3;
  for (double w = w_prev * 1.05; w < 1e4 / l.ts; w *= 1.05) {
    if (phase(w) <= -kPi) {
      const double wc = Bisect([&](double x) { return phase(x) + kPi; }, w_prev, w);
      const double g = 1.0 / gain(wc);
      return {g, Db(g), wc};
    }
    w_prev = w;
  }
  return {kInf, kInf, kNaN};
}

double KpForGainMargin(PiLoop loop, double margin_db) {
  loop.kp = 1.0;
  const GainMargin m = DiscreteGainMargin(loop);
  if (!std::isfinite(m.gain)) throw std::invalid_argument("KpForGainMargin: the loop has no phase crossover");
  return m.gain / std::pow(10.0, margin_db / 20.0);
}

double ClosedLoopBandwidth(const PiLoop& l, int points) {
  CheckLoop(l);
  const double w_nyq = kPi / l.ts;
  const double level = std::pow(10.0, -3.0 / 20.0);
  auto f = [&](double w) { return std::abs(PiClosedLoop(l, w)) - level; };
  double w_prev = w_nyq / points;
  if (f(w_prev) < 0) return w_prev;
  for (int i = 2; i <= points; ++i) {
    const double w = w_nyq * i / points;
    if (f(w) < 0) return Bisect(f, w_prev, w);
    w_prev = w;
  }
  return kNaN;
}

double ClosedLoopPeakDb(const PiLoop& l, int points) {
  CheckLoop(l);
  const double w_nyq = kPi / l.ts;
  double peak = 0.0;
  for (int i = 1; i <= points; ++i) peak = std::max(peak, std::abs(PiClosedLoop(l, w_nyq * i / points)));
  return Db(peak);
}

PiDesign DesignPi(const PlantConfig& plant, const PiConfig& config, std::optional<double> fixed_kp) {
  if (fixed_kp && !(*fixed_kp > 0)) throw std::invalid_argument("DesignPi: kp must be > 0");
  if (!(config.tracking_ratio > 0)) throw std::invalid_argument("DesignPi: tracking_ratio must be > 0");
  PiDesign d;
  d.sharing = config.sharing;
  d.motor2_fraction = config.sharing == MotorSharing::kSplit ? config.motor2_fraction : 0.0;
  d.ts = plant.ts;
  for (Region r : {Region::kPositive, Region::kNegative}) {
    const FirstOrderModel& m1 = plant.motors[0].model(r);
    const FirstOrderModel& m2 = plant.motors[1].model(r);
    PiRegionDesign& rd = d.region[static_cast<std::size_t>(Index(r))];
    rd.b = {m1.A0 / m1.tau, m2.A0 / m2.tau};
    double A0 = m1.A0;
    double tau = m1.tau;
    if (config.sharing == MotorSharing::kSplit) {
      // The motor mix on the combined pole of eq. 3.9.
      const double a = CombinedModel(plant, r).a;
      tau = -1.0 / a;
      A0 = ((1.0 - d.motor2_fraction) * rd.b[0] + d.motor2_fraction * rd.b[1]) * tau;
    }
    rd.loop = {A0, tau, plant.ts, tau, 1.0};
    rd.loop.kp = fixed_kp ? *fixed_kp : KpForGainMargin(rd.loop, config.gain_margin_db);
    rd.ki_tustin = rd.loop.kp * plant.ts / (2.0 * rd.loop.Ti);
    rd.back_calculation =
        config.anti_windup ? std::min(plant.ts / (config.tracking_ratio * rd.loop.Ti), 1.0) : 0.0;
    rd.margin = DiscreteGainMargin(rd.loop);
    rd.continuous_margin = ContinuousDelayGainMargin(rd.loop);
    rd.bandwidth_rad_s = ClosedLoopBandwidth(rd.loop);
    rd.peak_db = ClosedLoopPeakDb(rd.loop);
    rd.poles = PiClosedLoopPoles(rd.loop);
  }
  return d;
}

PiController::PiController(std::string name, const PiDesign& design, const ControlLimits& limits)
    : name_(std::move(name)), design_(design), limits_(limits) {
  for (const auto& r : design_.region)
    if (!(r.loop.kp > 0) || !(r.b[0] > 0) || !(r.b[1] > 0))
      throw std::invalid_argument("PiController: the design needs kp > 0 and positive motor gains");
}

void PiController::Reset(double y0) noexcept {
  selector_.Reset(y0);
  integrator_ = 0.0;
  e_prev_ = kNaN;
}

ControlOutput PiController::Compute(const ControlInput& in) noexcept {
  bool changed = false;
  const Region region = selector_.Update(in.y, changed);
  const PiRegionDesign& d = design_.region[static_cast<std::size_t>(Index(region))];
  const double e = in.r - in.y;
  const double e_prev = std::isnan(e_prev_) ? e : e_prev_;
  integrator_ += d.ki_tustin * (e + e_prev);
  const double v = d.loop.kp * e + integrator_;

  auto clamp = [this](int i, double u) { return std::clamp(u, limits_.u_min[i], limits_.u_max[i]); };
  const double b1 = d.b[0], b2 = d.b[1];
  ControlOutput out;
  double v_applied = 0.0;
  switch (design_.sharing) {
    case MotorSharing::kMotor1:
      out.u[0] = clamp(0, v);
      out.u[1] = 0.0;
      v_applied = out.u[0];
      break;
    case MotorSharing::kSplit: {
      const double f = design_.motor2_fraction;
      out.u[0] = clamp(0, (1.0 - f) * v);
      out.u[1] = clamp(1, f * v);
      v_applied = (b1 * out.u[0] + b2 * out.u[1]) / ((1.0 - f) * b1 + f * b2);
      break;
    }
    case MotorSharing::kOverflow:
      out.u[0] = clamp(0, v);
      out.u[1] = clamp(1, (v - out.u[0]) * b1 / b2);
      v_applied = out.u[0] + out.u[1] * b2 / b1;
      break;
  }
  integrator_ += d.back_calculation * (v_applied - v);
  e_prev_ = e;
  return out;
}

}  // namespace rigmpc
