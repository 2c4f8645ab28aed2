#include "rigmpc/mpc/mpc_config.hpp"

#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc {
namespace {

std::array<double, 2> ReadPair(const YamlNode& map, const std::string& key) {
  const YamlNode node = map[key];
  const auto v = node.AsDoubles();
  if (v.size() != 2) node.Fail("expected [motor1, motor2]");
  if (!(v[0] >= 0 && v[1] >= 0)) node.Fail("weights must be >= 0");
  return {v[0], v[1]};
}

// The QP's formulation and its solver. The sparse formulation has one solver, "sparse" (the
// default there); the condensed one takes any backend (dense by default).
void ReadFormulationAndBackend(const YamlNode& n, MpcConfig& c) {
  if (const auto f = n.Optional("formulation")) {
    const std::string v = f->AsString();
    if (v == "condensed") c.formulation = MpcFormulation::kCondensed;
    else if (v == "sparse") c.formulation = MpcFormulation::kSparse;
    else f->Fail("must be condensed or sparse, got '" + v + "'");
  }
  const bool sparse = c.formulation == MpcFormulation::kSparse;
  c.backend = sparse ? "sparse" : "dense";
  if (const auto b = n.Optional("backend")) {
    c.backend = b->AsString();
    if (sparse && c.backend != "sparse")
      b->Fail("the sparse formulation solves with the sparse backend, got '" + c.backend + "'");
    if (!QpBackendAvailable(c.backend)) {
      std::string known;
      for (const std::string& name : QpBackendNames()) known += (known.empty() ? "" : ", ") + name;
      b->Fail("unknown or unavailable QP backend '" + c.backend + "' (known: " + known + ")");
    }
  }
}

}  // namespace

MpcConfig ParseMpcConfig(const YamlNode& n) {
  n.CheckKeys({"horizon", "formulation", "backend", "tracking_weight", "input_weights", "move_weights", "motor2_penalty",
               "l1_weight", "rate_limit", "soft_speed_limit", "soft_limit_penalty", "terminal_cost",
               "friction_feedforward", "friction_smoothing", "friction_uncertainty", "friction_standstill_band", "motor2_threshold", "delay_hedge_margin", "landing_time_constant", "region_hysteresis", "max_iterations"});
  MpcConfig c;
  c.horizon = static_cast<int>(n["horizon"].AsInt());
  if (c.horizon < 1 || c.horizon > 2000) n["horizon"].Fail("must be in [1, 2000], got " + std::to_string(c.horizon));
  ReadFormulationAndBackend(n, c);
  c.tracking_weight = ReadPositive(n, "tracking_weight");
  c.input_weights = ReadPair(n, "input_weights");
  if (!(c.input_weights[0] > 0 && c.input_weights[1] > 0))
    n["input_weights"].Fail("must be > 0 (the QP's Hessian must stay positive definite)");
  c.move_weights = ReadPair(n, "move_weights");
  const std::string penalty = n["motor2_penalty"].AsString();
  if (penalty == "quadratic") c.motor2_penalty = Motor2Penalty::kQuadratic;
  else if (penalty == "l1") c.motor2_penalty = Motor2Penalty::kL1;
  else n["motor2_penalty"].Fail("must be quadratic or l1, got '" + penalty + "'");
  c.l1_weight = ReadNonNegative(n, "l1_weight");
  c.rate_limit = ReadNonNegative(n, "rate_limit");
  c.soft_speed_limit = n["soft_speed_limit"].AsBool();
  c.soft_limit_penalty = ReadPositive(n, "soft_limit_penalty");
  c.terminal_cost = n["terminal_cost"].AsBool();
  c.friction_feedforward = n["friction_feedforward"].AsBool();
  c.friction_smoothing = ReadPositive(n, "friction_smoothing");
  c.friction_uncertainty = ReadInRange(n, "friction_uncertainty", 0.0, 1.0, c.friction_uncertainty);
  c.friction_standstill_band = ReadInRange(n, "friction_standstill_band", 0.0, 7.0, c.friction_standstill_band);
  c.motor2_threshold = ReadNonNegative(n, "motor2_threshold");
  c.delay_hedge_margin = ReadInRange(n, "delay_hedge_margin", 0.0, 0.5, c.delay_hedge_margin);
  c.landing_time_constant = ReadInRange(n, "landing_time_constant", 0.0, 0.1, c.landing_time_constant);
  c.region_hysteresis = ReadNonNegative(n, "region_hysteresis");
  c.max_iterations = static_cast<int>(n["max_iterations"].AsInt());
  if (c.max_iterations < 0) n["max_iterations"].Fail("must be >= 0");
  return c;
}

}  // namespace rigmpc
