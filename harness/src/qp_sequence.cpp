#include "rigmpc/harness/qp_sequence.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>

#include "rigmpc/harness/percentile.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/model/yaml_node.hpp"
#include "rigmpc/mpc/qp_dense.hpp"
#include "rigmpc/mpc/sparse_mpc.hpp"

namespace rigmpc {
namespace {

// Records the MPC's QP after each Compute (allocates: a measurement tool, not the real-time path).
class RecordingController final : public Controller {
 public:
  RecordingController(MpcController& inner, QpSequence& seq) : inner_(inner), seq_(seq) {}
  std::string_view name() const noexcept override { return inner_.name(); }
  int preview_length() const noexcept override { return inner_.preview_length(); }
  bool uses_friction_model() const noexcept override { return inner_.uses_friction_model(); }
  void Reset(double y0) noexcept override {
    inner_.Reset(y0);
    reset_ = true;
    reset_x0_ = y0;
  }
  ControlOutput Compute(const ControlInput& in) noexcept override {
    QpSequenceTick t;
    t.x0 = in.y_hat;
    t.d = in.d_hat;
    t.r.assign(in.preview.begin(), in.preview.end());
    t.v_prev[0] = inner_.v_prev()[0];
    t.v_prev[1] = inner_.v_prev()[1];
    t.reset = reset_;
    t.reset_x0 = reset_x0_;
    reset_ = false;
    const ControlOutput out = inner_.Compute(in);
    const Region r = inner_.last_step().region;
    const CondensedMpc& mpc = *inner_.mpc().condensed();
    const QpData& qp = mpc.qp(r);
    t.qp = static_cast<int>(r);
    t.g = qp.g;
    t.lb = qp.lb;
    t.ub = qp.ub;
    t.lbA = qp.lbA;
    t.ubA = qp.ubA;
    t.z = inner_.mpc().condensed()->solver(r).solution();
    seq_.ticks.push_back(std::move(t));
    return out;
  }

 private:
  MpcController& inner_;
  QpSequence& seq_;
  bool reset_{false};
  double reset_x0_{};
};

nlohmann::json ToJson(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double x = v(i);
    if (std::isinf(x)) j.push_back(x > 0 ? "inf" : "-inf");
    else j.push_back(x);
  }
  return j;
}

nlohmann::json ToJson(const Eigen::MatrixXd& m) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) j.push_back(ToJson(Eigen::VectorXd(m.row(i).transpose())));
  return j;
}

Eigen::VectorXd VectorFrom(const nlohmann::json& j, const std::string& where, Eigen::Index size) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != size)
    throw ConfigError(where + ": expected an array of " + std::to_string(size) + " numbers");
  Eigen::VectorXd v(size);
  for (Eigen::Index i = 0; i < size; ++i) {
    const auto& x = j[static_cast<std::size_t>(i)];
    if (x.is_number()) v(i) = x.get<double>();
    else if (x == "inf") v(i) = std::numeric_limits<double>::infinity();
    else if (x == "-inf") v(i) = -std::numeric_limits<double>::infinity();
    else throw ConfigError(where + "[" + std::to_string(i) + "]: expected a number, \"inf\" or \"-inf\"");
  }
  return v;
}

Eigen::MatrixXd MatrixFrom(const nlohmann::json& j, const std::string& where, Eigen::Index rows, Eigen::Index cols) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != rows)
    throw ConfigError(where + ": expected " + std::to_string(rows) + " rows");
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    m.row(i) = VectorFrom(j[static_cast<std::size_t>(i)], where + "[" + std::to_string(i) + "]", cols).transpose();
  return m;
}

}  // namespace

void ShiftActiveSetInto(const QpSolver& from, QpSolver& to, int stage_vars, int stage_rows,
                        std::vector<ActiveSide>& warm) {
  ShiftActiveSet(from.active_set(), from.dims().n, stage_vars, stage_rows, warm);
  to.SetWarmStart(warm);
}

QpSequence RecordQpSequence(const SimulationSetup& setup, MpcConfig mpc, const std::vector<Scenario>& scenarios) {
  QpSequence seq;
  // The condensed QPs are what is recorded (on the real-time solver), without the delay hedge: the
  // plain MPC's QP, which every form and backend solves (the hedge's rows are the condensed form's
  // and act in a run's first approaches only).
  mpc.formulation = MpcFormulation::kCondensed;
  mpc.backend = "dense";
  mpc.delay_hedge_margin = 0.0;
  MpcController controller(setup.plant, mpc);
  const CondensedMpc& condensed = *controller.mpc().condensed();
  seq.plant = setup.plant;
  seq.mpc = mpc;
  seq.has_inputs = true;
  seq.horizon = condensed.horizon();
  seq.stage_vars = condensed.stage_vars();
  seq.stage_rows = seq.horizon > 0 ? static_cast<int>(condensed.qp(Region::kPositive).A.rows()) / seq.horizon : 0;
  for (Region r : {Region::kPositive, Region::kNegative}) seq.problems.push_back(condensed.qp(r));
  RecordingController recorder(controller, seq);
  for (const Scenario& s : scenarios) Simulate(recorder, setup, s);
  return seq;
}

void WriteQpSequence(const QpSequence& seq, const std::string& path) {
  nlohmann::json j;
  j["format"] = "rigmpc-qp-sequence-1";
  j["problem"] = "minimize 0.5 z'Hz + g'z s.t. lb <= z <= ub, lbA <= A z <= ubA";
  j["horizon"] = seq.horizon;
  j["stage_vars"] = seq.stage_vars;
  j["stage_rows"] = seq.stage_rows;
  for (const QpData& qp : seq.problems) j["problems"].push_back({{"H", ToJson(qp.H)}, {"A", ToJson(qp.A)}});
  for (const QpSequenceTick& t : seq.ticks) {
    nlohmann::json tj = {{"qp", t.qp}, {"g", ToJson(t.g)}, {"lb", ToJson(t.lb)}, {"ub", ToJson(t.ub)},
                         {"lbA", ToJson(t.lbA)}, {"ubA", ToJson(t.ubA)}, {"z", ToJson(t.z)}};
    if (seq.has_inputs) {  // the MPC's inputs (informative: ReadQpSequence does not need them)
      tj["x0"] = t.x0;
      tj["d"] = t.d;
      tj["r"] = t.r;
      tj["v_prev"] = {t.v_prev[0], t.v_prev[1]};
      if (t.reset) tj["reset_x0"] = t.reset_x0;
    }
    j["ticks"].push_back(std::move(tj));
  }
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  f << j.dump() << "\n";
}

QpSequence ReadQpSequence(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ConfigError(path + ": cannot be read");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(f);
  } catch (const nlohmann::json::parse_error& e) {
    throw ConfigError(path + ": not JSON: " + e.what());
  }
  auto need = [&](const char* key) -> const nlohmann::json& {
    if (!j.contains(key)) throw ConfigError(path + ": missing key '" + key + "'");
    return j[key];
  };
  QpSequence seq;
  try {
    seq.horizon = need("horizon").get<int>();
    seq.stage_vars = need("stage_vars").get<int>();
    seq.stage_rows = need("stage_rows").get<int>();
    int p = 0;
    for (const auto& pj : need("problems")) {
      const std::string where = path + ": problems[" + std::to_string(p++) + "]";
      QpData qp;
      const auto n = static_cast<Eigen::Index>(pj.at("H").size());
      qp.H = MatrixFrom(pj.at("H"), where + ".H", n, n);
      const auto m = static_cast<Eigen::Index>(pj.at("A").size());
      qp.A = MatrixFrom(pj.at("A"), where + ".A", m, n);
      qp.stage_vars = seq.stage_vars;
      seq.problems.push_back(qp);
    }
    int k = 0;
    for (const auto& tj : need("ticks")) {
      const std::string where = path + ": ticks[" + std::to_string(k++) + "]";
      QpSequenceTick t;
      t.qp = tj.at("qp").get<int>();
      if (t.qp < 0 || t.qp >= static_cast<int>(seq.problems.size())) throw ConfigError(where + ".qp: no such problem");
      const QpData& qp = seq.problems[static_cast<std::size_t>(t.qp)];
      const Eigen::Index n = qp.H.rows(), m = qp.A.rows();
      t.g = VectorFrom(tj.at("g"), where + ".g", n);
      t.lb = VectorFrom(tj.at("lb"), where + ".lb", n);
      t.ub = VectorFrom(tj.at("ub"), where + ".ub", n);
      t.lbA = VectorFrom(tj.at("lbA"), where + ".lbA", m);
      t.ubA = VectorFrom(tj.at("ubA"), where + ".ubA", m);
      t.z = VectorFrom(tj.at("z"), where + ".z", n);
      seq.ticks.push_back(std::move(t));
    }
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(path + ": malformed: " + e.what());
  }
  for (std::size_t i = 0; i < seq.problems.size(); ++i) {
    // The problems carry the first tick's vectors so that Setup() sees a complete QP.
    for (const auto& t : seq.ticks)
      if (t.qp == static_cast<int>(i)) {
        seq.problems[i].g = t.g;
        seq.problems[i].lb = t.lb;
        seq.problems[i].ub = t.ub;
        seq.problems[i].lbA = t.lbA;
        seq.problems[i].ubA = t.ubA;
        break;
      }
  }
  return seq;
}

namespace {

// The sparse MPC replayed on the recorded inputs: every tick in order (its warm start and gain
// schedule follow the sequence), `passes` times, each tick keeping its fastest pass.
// The distribution of the per-tick times and iteration counts into `out`.
void SummarizeTimes(const std::vector<double>& best, const std::vector<double>& iterations, SolveTiming& out) {
  out.median_us = Percentile(best, 0.5, 0.0);
  out.p99_us = Percentile(best, 0.99, 0.0);
  out.max_us = Percentile(best, 1.0, 0.0);
  out.iterations_median = Percentile(iterations, 0.5, 0.0);
  std::map<int, std::vector<double>> times;
  for (std::size_t k = 0; k < best.size(); ++k) times[static_cast<int>(iterations[k])].push_back(best[k]);
  for (const auto& [it, us] : times)
    out.by_iterations.push_back({it, static_cast<int>(us.size()), Percentile(us, 0.5, 0.0)});
}

SolveTiming TimeSparseMpc(const QpSequence& seq, int passes) {
  using Clock = std::chrono::steady_clock;
  SolveTiming out;
  out.backend = "sparse";
  out.form = "sparse MPC";
  out.horizon = seq.horizon;
  out.ticks = static_cast<int>(seq.ticks.size());
  MpcConfig cfg = seq.mpc;
  cfg.horizon = seq.horizon;
  cfg.formulation = MpcFormulation::kSparse;
  cfg.backend = "sparse";
  SparseMpc mpc(seq.plant, cfg);
  std::vector<double> best(seq.ticks.size(), std::numeric_limits<double>::infinity());
  std::vector<double> iterations(seq.ticks.size(), 0.0);
  Eigen::VectorXd v(2 * seq.horizon), w;
  const int sv = seq.stage_vars;
  for (int pass = 0; pass < passes; ++pass) {
    mpc.Reset(seq.ticks.empty() ? 0.0 : seq.ticks.front().x0);
    for (std::size_t k = 0; k < seq.ticks.size(); ++k) {
      const QpSequenceTick& t = seq.ticks[k];
      if (t.reset) mpc.Reset(t.reset_x0);
      const auto t0 = Clock::now();
      const MpcStep& s = mpc.Solve(t.x0, t.d, t.r, t.v_prev);
      const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
      best[k] = std::min(best[k], us);
      iterations[k] = s.qp.iterations;
      if (pass == 0) {
        if (s.qp.status != QpStatus::kSolved || s.fallback) ++out.failures;
        // The MPC cost of the recorded (condensed) plan against the sparse MPC's own.
        for (int j = 0; j < seq.horizon; ++j) {
          const Eigen::Index q = static_cast<Eigen::Index>(j) * sv;
          v(2 * j) = t.z(q);
          v(2 * j + 1) = sv == 3 ? t.z(q + 1) - t.z(q + 2) : t.z(q + 1);
        }
        mpc.LiftCommands(v, w);
        const double ref = mpc.Cost(w), got = mpc.cost();
        out.max_objective_gap = std::max(out.max_objective_gap, std::abs(got - ref) / (1.0 + std::abs(ref)));
      }
    }
  }
  SummarizeTimes(best, iterations, out);
  return out;
}

}  // namespace

SolveTiming TimeBackend(const QpSequence& seq, const std::string& backend, int passes, int stride) {
  if (backend == "sparse" && seq.has_inputs) return TimeSparseMpc(seq, passes);
  using Clock = std::chrono::steady_clock;
  SolveTiming out;
  out.backend = backend;
  out.form = "condensed QP";
  out.horizon = seq.horizon;
  out.ticks = static_cast<int>(seq.ticks.size());
  const bool floor_matvec = backend == "matvec", floor_unc = backend == "unconstrained";
  const std::string solver_name = (floor_matvec || floor_unc) ? "dense" : backend;
  std::vector<std::unique_ptr<QpSolver>> solvers;
  for (const QpData& qp : seq.problems) {
    auto s = MakeQpSolver(solver_name);
    QpData full = qp;
    if (full.g.size() != full.H.rows()) {
      full.g = Eigen::VectorXd::Zero(full.H.rows());
      full.lb = Eigen::VectorXd::Constant(full.H.rows(), -1e3);
      full.ub = Eigen::VectorXd::Constant(full.H.rows(), 1e3);
      full.lbA = Eigen::VectorXd::Constant(full.A.rows(), -1e3);
      full.ubA = Eigen::VectorXd::Constant(full.A.rows(), 1e3);
    }
    s->Setup(full);
    solvers.push_back(std::move(s));
  }
  std::vector<double> best(seq.ticks.size(), std::numeric_limits<double>::infinity());
  std::vector<double> iterations(seq.ticks.size(), 0.0);
  std::vector<ActiveSide> warm(seq.problems.empty() ? 0 : static_cast<std::size_t>(seq.problems[0].dims().constraints()));
  Eigen::VectorXd work(seq.problems.empty() ? 0 : seq.problems[0].H.rows());
  double sink = 0.0;
  for (int pass = 0; pass < passes; ++pass) {
    int last_qp = -1;
    for (std::size_t k = 0; k < seq.ticks.size(); ++k) {
      if (stride > 1 && k % static_cast<std::size_t>(stride) != 0) continue;
      const QpSequenceTick& t = seq.ticks[k];
      QpSolver& s = *solvers[static_cast<std::size_t>(t.qp)];
      s.UpdateVectors(t.g, t.lb, t.ub, t.lbA, t.ubA);
      // As the MPC: the last tick's active set shifted, into the other region's solver too (a
      // backend without SetWarmStart() starts that one cold).
      if (t.qp == last_qp) {
        s.ShiftWarmStart(seq.stage_vars, seq.stage_rows);
      } else if (last_qp >= 0) {
        ShiftActiveSetInto(*solvers[static_cast<std::size_t>(last_qp)], s, seq.stage_vars, seq.stage_rows, warm);
      }
      last_qp = t.qp;
      const auto t0 = Clock::now();
      if (floor_matvec) {
        work.noalias() = seq.problems[static_cast<std::size_t>(t.qp)].H * t.g;
        sink += work(0);
      } else if (floor_unc) {
        static_cast<DenseQpSolver&>(s).SolveUnconstrained(work);
        sink += work(0);
      } else {
        const QpResult r = s.Solve();
        iterations[k] = r.iterations;
        if (pass == 0) {
          if (r.status != QpStatus::kSolved) ++out.failures;
          const QpData& qp = seq.problems[static_cast<std::size_t>(t.qp)];
          auto objective = [&](const Eigen::VectorXd& z) { return 0.5 * z.dot(qp.H * z) + t.g.dot(z); };
          const double ref = objective(t.z), got = objective(s.solution());
          out.max_objective_gap = std::max(out.max_objective_gap, std::abs(got - ref) / (1.0 + std::abs(ref)));
        }
      }
      const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
      best[k] = std::min(best[k], us);
    }
  }
  if (sink == 12345.678) out.failures = -1;  // keeps the floors from being optimized away
  if (stride > 1) {  // only the timed ticks
    std::vector<double> timed, its;
    for (std::size_t k = 0; k < best.size(); k += static_cast<std::size_t>(stride)) {
      timed.push_back(best[k]);
      its.push_back(iterations[k]);
    }
    best.swap(timed);
    iterations.swap(its);
    out.ticks = static_cast<int>(best.size());
  }
  SummarizeTimes(best, iterations, out);
  return out;
}

}  // namespace rigmpc
