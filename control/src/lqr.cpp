#include "rigmpc/control/lqr.hpp"

#include <algorithm>
#include <stdexcept>

#include "rigmpc/model/riccati.hpp"

namespace rigmpc {

LqrConfig ParseLqrConfig(const YamlNode& n) {
  n.CheckKeys({"Q", "R"});
  LqrConfig c;
  c.Q = ReadPositive(n, "Q");
  const YamlNode r = n["R"];
  const std::vector<double> R = r.AsDoubles();
  if (R.size() != 2) r.Fail("expected [r1, r2] (the diagonal of R), got " + std::to_string(R.size()) + " values");
  for (double v : R)
    if (!(v > 0)) r.Fail("entries must be > 0 (R must be positive definite)");
  c.R = {R[0], R[1]};
  return c;
}

LqrGains DesignLqr(const DiscreteScalarModel& model, const LqrConfig& config) {
  Eigen::MatrixXd A(1, 1), B(1, 2), Q(1, 1), R = Eigen::MatrixXd::Zero(2, 2);
  A << model.Ad;
  B << model.Bd(0), model.Bd(1);
  Q << config.Q;
  R.diagonal() << config.R[0], config.R[1];
  const DareSolution s = SolveDare(A, B, Q, R);
  LqrGains g;
  g.model = model;
  g.P = s.P(0, 0);
  g.K = s.K.col(0);
  const Eigen::Vector2d Rinv_Bt(model.Bd(0) / config.R[0], model.Bd(1) / config.R[1]);
  g.N = Rinv_Bt * (1.0 - model.Ad) / model.Bd.dot(Rinv_Bt);
  g.closed_loop_pole = model.Ad - model.Bd.dot(g.K);
  return g;
}

std::array<LqrGains, 2> DesignLqr(const PlantConfig& plant, const LqrConfig& config) {
  return {DesignLqr(Discretize(CombinedModel(plant, Region::kPositive), plant.ts), config),
          DesignLqr(Discretize(CombinedModel(plant, Region::kNegative), plant.ts), config)};
}

LqrController::LqrController(std::string name, const std::array<LqrGains, 2>& gains, const ControlLimits& limits)
    : name_(std::move(name)), gains_(gains), limits_(limits) {}

ControlOutput LqrController::Compute(const ControlInput& in) noexcept {
  bool changed = false;
  const LqrGains& g = gains_[static_cast<std::size_t>(Index(selector_.Update(in.y, changed)))];
  ControlOutput out;
  for (int i = 0; i < 2; ++i)
    out.u[i] = std::clamp(g.N(i) * in.r - g.K(i) * (in.y - in.r), limits_.u_min[i], limits_.u_max[i]);
  return out;
}

}  // namespace rigmpc
