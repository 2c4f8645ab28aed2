#include "rigmpc/control/lqi.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "rigmpc/model/riccati.hpp"

namespace rigmpc {
namespace {

std::array<double, 2> ReadDiagonal(const YamlNode& n, const std::string& key, const char* what) {
  const YamlNode node = n[key];
  const std::vector<double> v = node.AsDoubles();
  if (v.size() != 2)
    node.Fail(std::string("expected [") + what + "] (a diagonal), got " + std::to_string(v.size()) + " values");
  for (double x : v)
    if (!(x > 0)) node.Fail("entries must be > 0");
  return {v[0], v[1]};
}

}  // namespace

LqiConfig ParseLqiConfig(const YamlNode& n) {
  n.CheckKeys({"Q", "R", "Ki", "tracking_time"});
  LqiConfig c;
  c.Q = ReadDiagonal(n, "Q", "q_x, q_integrator");
  c.R = ReadDiagonal(n, "R", "r1, r2");
  c.Ki = ReadPositive(n, "Ki");
  c.tracking_time = ReadPositive(n, "tracking_time");
  return c;
}

LqiLoop LqiClosedLoop(const DiscreteScalarModel& model, const Eigen::Matrix2d& K, double Ki) {
  const double ts = model.ts;
  const double bx = model.Bd.dot(K.col(0));
  const double bz = model.Bd.dot(K.col(1)) * Ki;
  LqiLoop l;
  l.M << model.Ad - bx + bz * ts / 2.0, -bz, -ts, 1.0;
  l.m << -bz * ts / 2.0, ts;
  return l;
}

std::array<std::complex<double>, 2> LqiClosedLoopPoles(const DiscreteScalarModel& model, const Eigen::Matrix2d& K,
                                                        double Ki) {
  const Eigen::Vector2cd ev = LqiClosedLoop(model, K, Ki).M.eigenvalues();
  return {ev(0), ev(1)};
}

std::complex<double> LqiClosedLoopResponse(const DiscreteScalarModel& model, const Eigen::Matrix2d& K, double Ki,
                                           double w) {
  const LqiLoop l = LqiClosedLoop(model, K, Ki);
  const std::complex<double> z = std::polar(1.0, w * model.ts);
  const Eigen::Matrix2cd A = z * Eigen::Matrix2cd::Identity() - l.M.cast<std::complex<double>>();
  const Eigen::Vector2cd x = A.partialPivLu().solve(l.m.cast<std::complex<double>>());
  return x(0);
}

LqiGains DesignLqi(const DiscreteScalarModel& model, const LqiConfig& config) {
  if (!(config.Ki > 0)) throw std::invalid_argument("DesignLqi: Ki must be > 0");
  Eigen::MatrixXd A(2, 2), B = Eigen::MatrixXd::Zero(2, 2), Q = Eigen::MatrixXd::Zero(2, 2),
                  R = Eigen::MatrixXd::Zero(2, 2);
  A << model.Ad, 0.0, -config.Ki * model.ts, 1.0;
  B.row(0) << model.Bd(0), model.Bd(1);
  Q.diagonal() << config.Q[0], config.Q[1];
  R.diagonal() << config.R[0], config.R[1];
  const DareSolution s = SolveDare(A, B, Q, R);
  LqiGains g;
  g.model = model;
  g.Ki = config.Ki;
  g.K = s.K;
  g.P = s.P;
  g.poles = LqiClosedLoopPoles(model, g.K, g.Ki);
  return g;
}

std::array<LqiGains, 2> DesignLqi(const PlantConfig& plant, const LqiConfig& config) {
  return {DesignLqi(Discretize(CombinedModel(plant, Region::kPositive), plant.ts), config),
          DesignLqi(Discretize(CombinedModel(plant, Region::kNegative), plant.ts), config)};
}

LqiController::LqiController(std::string name, const std::array<LqiGains, 2>& gains, const LqiConfig& config,
                             const ControlLimits& limits)
    : name_(std::move(name)), gains_(gains), limits_(limits) {
  if (!(config.tracking_time > 0)) throw std::invalid_argument("LqiController: tracking_time must be > 0");
  for (const auto& g : gains_)
    if (!(g.Ki > 0) || !(g.K.col(1).squaredNorm() > 0))
      throw std::invalid_argument("LqiController: the design needs Ki > 0 and a nonzero integrator gain");
  back_calculation_ = config.anti_windup ? std::min(gains_[0].model.ts / config.tracking_time, 1.0) : 0.0;
}

void LqiController::Reset(double y0) noexcept {
  selector_.Reset(y0);
  xi_ = 0.0;
  e_prev_ = 0.0;
  has_prev_ = false;
}

ControlOutput LqiController::Compute(const ControlInput& in) noexcept {
  bool changed = false;
  const Region region = selector_.Update(in.y, changed);
  const LqiGains& g = gains_[static_cast<std::size_t>(Index(region))];
  if (changed) {
    // Bumpless switch: the new region's integrator value that best reproduces the old command.
    const LqiGains& old = gains_[static_cast<std::size_t>(1 - Index(region))];
    const Eigen::Vector2d u_old = -old.K.col(0) * in.y - old.K.col(1) * (old.Ki * xi_);
    const Eigen::Vector2d kz = g.K.col(1);
    xi_ = -kz.dot(u_old + g.K.col(0) * in.y) / (g.Ki * kz.squaredNorm());
  }
  const double e = in.r - in.y;
  const double ts = g.model.ts;
  xi_ += 0.5 * ts * (e + (has_prev_ ? e_prev_ : e));
  e_prev_ = e;
  has_prev_ = true;

  const Eigen::Vector2d u_free = -g.K.col(0) * in.y - g.K.col(1) * (g.Ki * xi_);
  ControlOutput out;
  bool clamped = false;
  for (int i = 0; i < 2; ++i) {
    out.u[i] = std::clamp(u_free(i), limits_.u_min[i], limits_.u_max[i]);
    clamped = clamped || out.u[i] != u_free(i);
  }
  if (clamped && back_calculation_ > 0) {
    const Eigen::Vector2d du(out.u[0] - u_free(0), out.u[1] - u_free(1));
    const Eigen::Vector2d kz = g.K.col(1);
    const double dz = -kz.dot(du) / kz.squaredNorm();  // least squares: -kz dz = du
    xi_ += back_calculation_ * dz / g.Ki;
  }
  return out;
}

}  // namespace rigmpc
