#include "rigmpc/control/loop_margins.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "rigmpc/mpc/condensed_mpc.hpp"

namespace rigmpc {
namespace {

// The first move's sensitivities at the operating point: v = Kx x0 + Kd d + Kv v_prev (+ const).
struct MoveGains {
  Eigen::Vector2d kx, kd;
  Eigen::Matrix2d kv;
};

MoveGains LinearizeMove(const PlantConfig& plant, const MpcConfig& config, double r0) {
  CondensedMpc mpc(plant, config);
  const Region region = RegionOf(r0);
  mpc.Reset(r0);
  std::vector<double> r(static_cast<std::size_t>(mpc.horizon()), r0);
  double v0[2];
  mpc.SteadyStateTarget(region, r0, 0.0, v0);
  auto solve = [&](double x0, double d, const double vp[2]) {
    const MpcStep& s = mpc.Solve(x0, d, r, vp);
    for (ActiveSide a : mpc.solver(region).active_set())
      if (a != ActiveSide::kInactive)
        throw std::invalid_argument("loop margins: a constraint is active at " + std::to_string(r0) + " V");
    return Eigen::Vector2d(s.v[0], s.v[1]);
  };
  constexpr double h = 1e-4;
  const Eigen::Vector2d base = solve(r0, 0.0, v0);
  MoveGains g;
  g.kx = (solve(r0 + h, 0.0, v0) - base) / h;
  g.kd = (solve(r0, h, v0) - base) / h;
  for (int i = 0; i < 2; ++i) {
    double vp[2] = {v0[0], v0[1]};
    vp[i] += h;
    g.kv.col(i) = (solve(r0, 0.0, vp) - base) / h;
  }
  return g;
}

// The controller from y to v1 as z_k = F z_{k-1} + G y_k, v1_k = H z_k with
// z = [w^, d^, v2_prev, s_0 .. s_D] (s: motor 1's last D + 1 moves, s_D the newest).
struct ControllerSs {
  Eigen::MatrixXd F;
  Eigen::VectorXd G;
  Eigen::RowVectorXd H;
};

ControllerSs BuildController(const DiscreteScalarModel& m, const Eigen::Vector2d& L, const MoveGains& g, int D) {
  const int n = 4 + D;
  auto step = [&](const Eigen::VectorXd& z, double y) {
    const double applied = z(3);
    const double w_pred = m.Ad * z(0) + m.Bd(0) * (applied + z(1));
    const double innov = y - w_pred;
    const double w = w_pred + L(0) * innov, d = z(1) + L(1) * innov;
    double x0 = w;
    for (int j = 1; j <= D; ++j) x0 = m.Ad * x0 + m.Bd(0) * (z(3 + j) + d);
    const Eigen::Vector2d v = g.kx * x0 + g.kd * d + g.kv * Eigen::Vector2d(z(3 + D), z(2));
    Eigen::VectorXd out(n);
    out << w, d, v(1), z.segment(4, D), v(0);
    return out;
  };
  ControllerSs c;
  c.F.resize(n, n);
  for (int i = 0; i < n; ++i) c.F.col(i) = step(Eigen::VectorXd::Unit(n, i), 0.0);
  c.G = step(Eigen::VectorXd::Zero(n), 1.0);
  c.H = Eigen::RowVectorXd::Unit(n, n - 1);
  return c;
}

}  // namespace

LoopMargins MpcLoopMargins(const PlantConfig& plant, const EstimatorConfig& estimator_config, const MpcConfig& mpc,
                           double r0, EstimateSource source) {
  using cd = std::complex<double>;
  const Region region = RegionOf(r0);
  const SpeedEstimator estimator(plant, estimator_config);
  const DiscreteScalarModel& m = estimator.model(region);
  const int D = std::clamp(plant.command_delay_ticks, 0, kMaxCommandDelayTicks);
  const Eigen::Vector2d gain = source == EstimateSource::kKalman ? estimator.gain(region) : Eigen::Vector2d(1.0, 0.0);
  const ControllerSs c = BuildController(m, gain, LinearizeMove(plant, mpc, r0), D);
  const int n = static_cast<int>(c.F.rows());

  // -C(z) P(z) on a log grid up to the Nyquist frequency, phase unwrapped from the low end.
  const double ts = plant.ts, nyquist = std::numbers::pi / ts;
  constexpr int kPoints = 20000;
  std::vector<double> w(kPoints), mag(kPoints), phase(kPoints);
  for (int i = 0; i < kPoints; ++i) {
    w[i] = 0.01 * std::pow(nyquist * 0.9999 / 0.01, static_cast<double>(i) / (kPoints - 1));
    const cd zinv = std::exp(cd(0.0, -w[i] * ts));
    const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(n, n);
    const cd C = (c.H.cast<cd>() * (I - c.F.cast<cd>() * zinv).partialPivLu().solve(c.G.cast<cd>()))(0);
    const cd P = std::pow(zinv, D) * m.Bd(0) * zinv / (1.0 - m.Ad * zinv);
    const cd loop = -C * P;
    mag[i] = std::abs(loop);
    double p = std::arg(loop) * 180.0 / std::numbers::pi;
    if (i > 0) p += 360.0 * std::round((phase[i - 1] - p) / 360.0);
    phase[i] = p;
  }
  LoopMargins out;
  out.operating_speed = r0;
  out.region = region;
  out.gain_margin_db = std::numeric_limits<double>::infinity();
  out.phase_margin_deg = std::numeric_limits<double>::infinity();
  out.delay_margin_ticks = std::numeric_limits<double>::infinity();
  out.phase_crossover_hz = std::numeric_limits<double>::quiet_NaN();
  for (int i = 1; i < kPoints; ++i) {
    const double f = w[i] / (2 * std::numbers::pi);
    if ((mag[i - 1] - 1.0) * (mag[i] - 1.0) <= 0.0 && mag[i - 1] != mag[i]) {
      const double a = (1.0 - mag[i - 1]) / (mag[i] - mag[i - 1]);
      const double ph = phase[i - 1] + a * (phase[i] - phase[i - 1]);
      const double wc = w[i - 1] + a * (w[i] - w[i - 1]);
      // The margin to the nearest -180 deg (mod 360) below the phase.
      const double pm = ph + 180.0 - 360.0 * std::floor((ph + 180.0) / 360.0 + 0.5);
      if (pm < out.phase_margin_deg) {
        out.phase_margin_deg = pm;
        out.crossover_hz = wc / (2 * std::numbers::pi);
      }
      out.delay_margin_ticks = std::min(out.delay_margin_ticks, pm * std::numbers::pi / 180.0 / wc / ts);
    }
    const double k0 = std::floor((phase[i - 1] + 180.0) / 360.0), k1 = std::floor((phase[i] + 180.0) / 360.0);
    if (k0 != k1) {
      const double gm = -20.0 * std::log10(0.5 * (mag[i - 1] + mag[i]));
      if (gm < out.gain_margin_db) {
        out.gain_margin_db = gm;
        out.phase_crossover_hz = f;
      }
    }
  }
  return out;
}

}  // namespace rigmpc
