// The QP solvers on synthetic condensed-MPC closed-loop sequences (qp_synthetic.hpp): per-solve
// time of the dense solver (warm-started from the shifted previous active set, as the MPC runs it)
// at N in {10, 20, 50, 100, 200}, its floors (one Hessian-vector product, the unconstrained solve),
// its cost per active-set iteration, and Ipopt at N = 20 and 200. Per-solve statistics are in the
// counters: median_us, p99_us, max_us, iterations (mean), active_ticks (fraction constrained).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "rigmpc/harness/percentile.hpp"
#include "rigmpc/harness/qp_sequence.hpp"
#include "rigmpc/harness/scenario_files.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/mpc/qp_dense.hpp"
#include "rigmpc/mpc/qp_ipopt.hpp"
#include "rigmpc/mpc/qp_synthetic.hpp"

namespace rigmpc {
namespace {

constexpr int kTicks = 800;

enum Variant { kBox = 0, kRowsAndSoft = 1 };

SyntheticMpcOptions Options(int horizon, Variant variant) {
  SyntheticMpcOptions o;
  o.horizon = horizon;
  if (variant == kRowsAndSoft) {
    o.du_max = 0.3;
    o.soft_speed_limit = true;
    o.y_max = 5.0;
  }
  return o;
}

const SyntheticQpSequence& Sequence(int horizon, Variant variant) {
  static std::map<std::pair<int, int>, SyntheticQpSequence> cache;
  auto key = std::make_pair(horizon, static_cast<int>(variant));
  auto it = cache.find(key);
  if (it == cache.end()) {
    it = cache.emplace(key, MakeSyntheticSequence(Options(horizon, variant), kTicks, 2024)).first;
  }
  return it->second;
}

// Per-solve timing: the benchmark's own time covers everything; the counters give the distribution.
class SolveTimes {
 public:
  explicit SolveTimes(std::size_t capacity) {
    us_.reserve(capacity);
    cpu_us_.reserve(capacity);
  }
  template <typename F>
  void Time(F&& f) {
    timespec c0{}, c1{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    us_.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    cpu_us_.push_back(1e6 * static_cast<double>(c1.tv_sec - c0.tv_sec) +
                      1e-3 * static_cast<double>(c1.tv_nsec - c0.tv_nsec));
  }
  // Wall-clock median, p99, max; and the same on thread CPU time (cpu_*: excludes preemption by
  // other processes, the honest number on a shared machine).
  void Report(benchmark::State& state) {
    if (us_.empty()) return;
    Add(state, us_, "");
    Add(state, cpu_us_, "cpu_");
  }

 private:
  static void Add(benchmark::State& state, std::vector<double>& v, const std::string& prefix) {
    std::sort(v.begin(), v.end());
    const auto at = [&](double q) {
      return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
    };
    state.counters[prefix + "median_us"] = at(0.5);
    state.counters[prefix + "p99_us"] = at(0.99);
    state.counters[prefix + "max_us"] = v.back();
  }
  std::vector<double> us_, cpu_us_;
};

void BM_Dense(benchmark::State& state) {
  const int horizon = static_cast<int>(state.range(0));
  const SyntheticQpSequence& seq = Sequence(horizon, static_cast<Variant>(state.range(1)));
  DenseQpSolver solver;
  solver.Setup(seq.qp);
  SolveTimes times(static_cast<std::size_t>(state.max_iterations));
  long iterations = 0, active = 0, failures = 0;
  int t = 0;
  for (auto _ : state) {
    times.Time([&] {
      solver.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
      const QpResult r = solver.Solve();
      solver.ShiftWarmStart(seq.stage_vars, seq.stage_rows);
      iterations += r.iterations;
      active += r.active_constraints > 0 ? 1 : 0;
      failures += r.status == QpStatus::kSolved ? 0 : 1;
    });
    benchmark::DoNotOptimize(solver.solution().data());
    t = (t + 1) % seq.size();
  }
  times.Report(state);
  const double solves = static_cast<double>(state.iterations());
  state.counters["iterations"] = static_cast<double>(iterations) / solves;
  state.counters["active_ticks"] = static_cast<double>(active) / solves;
  state.counters["failures"] = static_cast<double>(failures);
  state.counters["n"] = seq.qp.dims().n;
  state.counters["m"] = seq.qp.dims().m_general;
}

// Cold solves of the constrained ticks only: time per active-set iteration (the cap's basis).
void BM_DenseIteration(benchmark::State& state) {
  const int horizon = static_cast<int>(state.range(0));
  const SyntheticQpSequence& seq = Sequence(horizon, static_cast<Variant>(state.range(1)));
  DenseQpSolver solver;
  solver.Setup(seq.qp);
  std::vector<int> hard;
  int max_working_set = 0;
  for (int t = 0; t < seq.size(); ++t) {
    solver.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
    const QpResult r = solver.Solve();
    if (r.iterations > 0) hard.push_back(t);
    max_working_set = std::max(max_working_set, r.active_constraints);
  }
  if (hard.empty()) {
    state.SkipWithError("no constrained tick");
    return;
  }
  long iterations = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const int t = hard[i];
    solver.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
    iterations += solver.Solve().iterations;
    benchmark::DoNotOptimize(solver.solution().data());
    i = (i + 1) % hard.size();
  }
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(state.iterations());
  state.counters["us_per_iteration"] = benchmark::Counter(
      static_cast<double>(iterations) * 1e-6,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["max_working_set"] = max_working_set;
  state.counters["n"] = seq.qp.dims().n;
}

void BM_HessianVector(benchmark::State& state) {
  const SyntheticQpSequence& seq = Sequence(static_cast<int>(state.range(0)), kBox);
  const Eigen::MatrixXd& H = seq.qp.H;
  Eigen::VectorXd x = seq.g[0], y(x.size());
  SolveTimes times(static_cast<std::size_t>(state.max_iterations));
  for (auto _ : state) {
    times.Time([&] { y.noalias() = H * x; });
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  times.Report(state);
}

void BM_Unconstrained(benchmark::State& state) {
  const SyntheticQpSequence& seq = Sequence(static_cast<int>(state.range(0)), kBox);
  DenseQpSolver solver;
  solver.Setup(seq.qp);
  Eigen::VectorXd z(seq.qp.dims().n);
  SolveTimes times(static_cast<std::size_t>(state.max_iterations));
  int t = 0;
  for (auto _ : state) {
    times.Time([&] {
      solver.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
      solver.SolveUnconstrained(z);
    });
    benchmark::DoNotOptimize(z.data());
    t = (t + 1) % seq.size();
  }
  times.Report(state);
}

void BM_Ipopt(benchmark::State& state) {
  const int horizon = static_cast<int>(state.range(0));
  const SyntheticQpSequence& seq = Sequence(horizon, static_cast<Variant>(state.range(1)));
  IpoptQpSolver solver;
  solver.Setup(seq.qp);
  SolveTimes times(static_cast<std::size_t>(state.max_iterations));
  long iterations = 0;
  int t = 0;
  const int stride = std::max(1, seq.size() / static_cast<int>(state.max_iterations));
  for (auto _ : state) {
    times.Time([&] {
      solver.UpdateVectors(seq.g[t], seq.lb[t], seq.ub[t], seq.lbA[t], seq.ubA[t]);
      iterations += solver.Solve().iterations;
    });
    t = (t + stride) % seq.size();
  }
  times.Report(state);
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(state.iterations());
}

// ---- The recorded closed-loop sequence (what `rigmpc bench` times) --------------------------------
//
// Timing method: the sequence (every tick of closed-loop runs of config/scenarios/*.yaml on the
// emulator, 15,400 QPs) is solved R = kPasses times in tick order, each pass warm-started exactly
// as the MPC does (the previous tick's active set shifted by one stage, across region switches
// too), so every pass does the same arithmetic on every QP. A QP's solve time is its minimum over
// the R passes (steady_clock around Solve() alone); the counters give the distribution of those
// minima over the QPs. Preemption, interrupts and page faults on the shared machine only ever add
// time, and they rarely hit the same QP in every pass, so the minimum removes them while keeping
// all of the algorithm's work (the iterations are identical in every pass). For comparison the
// counters also hold the distribution of the per-QP medians (med_*) and of the first pass alone
// (raw_*: one measurement per QP, what a single closed-loop run would see).
// Per-QP log: RIGMPC_QP_LOG=FILE.csv writes one row per QP (the last horizon run wins; filter with
// --benchmark_filter=DenseClosedLoop/N:20).

constexpr int kPasses = 7;

const QpSequence& ClosedLoopSequence(int horizon) {
  static std::map<int, QpSequence> cache;
  auto it = cache.find(horizon);
  if (it != cache.end()) return it->second;
  const std::string dir = RIGMPC_SOURCE_DIR "/config/";
  const SimulationSetup setup = LoadSimulationSetup(dir + "rig.yaml", dir + "emulator.yaml");
  MpcConfig mpc = ParseMpcConfig(LoadRigConfig(dir + "rig.yaml").root["mpc"]);
  mpc.horizon = horizon;
  std::vector<Scenario> scenarios;
  for (const auto& f : ScenarioFiles(dir + "rig.yaml", "qp_bench", false)) scenarios.push_back(LoadScenario(f));
  return cache.emplace(horizon, RecordQpSequence(setup, mpc, scenarios)).first->second;
}

void BM_DenseClosedLoop(benchmark::State& state) {
  const int horizon = static_cast<int>(state.range(0));
  const QpSequence& seq = ClosedLoopSequence(horizon);
  const std::size_t ticks = seq.ticks.size();
  std::vector<double> us(ticks * kPasses);
  std::vector<int> iterations(ticks);
  std::vector<QpStatus> status(ticks);
  std::vector<DenseSolveStats> stats(ticks);
  std::vector<double> gap(ticks), charged(ticks);
  int cap = 0;
  for (auto _ : state) {
    for (int pass = 0; pass < kPasses; ++pass) {
      std::vector<std::unique_ptr<DenseQpSolver>> solvers;
      for (const QpData& qp : seq.problems) {
        solvers.push_back(std::make_unique<DenseQpSolver>());
        solvers.back()->Setup(qp);
        if (state.range(1) == 0)  // the plain active-set rule: one constraint per iteration, no seeding
          solvers.back()->set_options({.seed_violated = false, .batch_rounds = 0});
      }
      cap = solvers[0]->iteration_cap();
      std::vector<ActiveSide> warm(static_cast<std::size_t>(seq.problems[0].dims().constraints()));
      int last = -1;
      for (std::size_t k = 0; k < ticks; ++k) {
        const QpSequenceTick& t = seq.ticks[k];
        DenseQpSolver& s = *solvers[static_cast<std::size_t>(t.qp)];
        s.UpdateVectors(t.g, t.lb, t.ub, t.lbA, t.ubA);
        if (last >= 0) ShiftActiveSetInto(*solvers[static_cast<std::size_t>(last)], s, seq.stage_vars, seq.stage_rows, warm);
        last = t.qp;
        const auto t0 = std::chrono::steady_clock::now();
        const QpResult r = s.Solve();
        const auto t1 = std::chrono::steady_clock::now();
        benchmark::DoNotOptimize(s.solution().data());
        us[k * kPasses + static_cast<std::size_t>(pass)] = std::chrono::duration<double, std::micro>(t1 - t0).count();
        if (pass == 0) {
          iterations[k] = r.iterations;
          status[k] = r.status;
          stats[k] = s.last_stats();
          charged[k] = s.charged_us();
          const QpData& qp = seq.problems[static_cast<std::size_t>(t.qp)];
          auto objective = [&](const Eigen::VectorXd& z) { return 0.5 * z.dot(qp.H * z) + t.g.dot(z); };
          gap[k] = (r.objective - objective(t.z)) / (1.0 + std::abs(objective(t.z)));
        }
      }
    }
  }
  std::vector<double> best(ticks), median(ticks), raw(ticks), its(ticks);
  for (std::size_t k = 0; k < ticks; ++k) {
    std::vector<double> r(us.begin() + static_cast<std::ptrdiff_t>(k * kPasses),
                          us.begin() + static_cast<std::ptrdiff_t>((k + 1) * kPasses));
    raw[k] = r[0];
    std::sort(r.begin(), r.end());
    best[k] = r[0];
    median[k] = r[kPasses / 2];
    its[k] = iterations[k];
  }
  PutMedianP99Max(state.counters, "", best, "_us");
  PutMedianP99Max(state.counters, "med_", median, "_us");
  PutMedianP99Max(state.counters, "raw_", raw, "_us");
  PutMedianP99Max(state.counters, "iterations_", its, "");
  int capped = 0, failed = 0, active = 0;
  double worst_gap = 0.0;
  for (std::size_t k = 0; k < ticks; ++k) {
    capped += status[k] == QpStatus::kMaxIterations;
    failed += status[k] != QpStatus::kSolved && status[k] != QpStatus::kMaxIterations;
    active += stats[k].working_set > 0;
    worst_gap = std::max(worst_gap, gap[k]);
  }
  // Measured time / the cost bound the cap charged, over the constrained QPs (> 1: not a bound).
  double worst_ratio = 0.0;
  for (std::size_t k = 0; k < ticks; ++k)
    if (stats[k].working_set > 0) worst_ratio = std::max(worst_ratio, best[k] / charged[k]);
  state.counters["time_over_bound_max"] = worst_ratio;
  // The same over the QPs whose bound is at least a tenth of the budget (where the cap can bind).
  double worst_large = 0.0;
  for (std::size_t k = 0; k < ticks; ++k)
    if (charged[k] >= 100.0) worst_large = std::max(worst_large, best[k] / charged[k]);
  state.counters["time_over_bound_max_100us"] = worst_large;
  state.counters["capped"] = capped;
  state.counters["failed"] = failed;
  state.counters["active_ticks"] = active;
  state.counters["ticks"] = static_cast<double>(ticks);
  state.counters["cap"] = cap;
  state.counters["max_objective_gap"] = worst_gap;
  state.counters["passes"] = kPasses;
  if (const char* log = std::getenv("RIGMPC_QP_LOG")) {
    if (FILE* f = std::fopen(log, "w")) {
      std::fprintf(f, "tick,region,min_us,median_us,first_us,max_us,iterations,status,warm_kept,warm_appends,"
                      "warm_removals,appends,removals,rebuilds,dependent,working_set,objective_gap,seeded,subproblems,batch_rounds,charged_us,free_form,form_switches,saturated\n");
      for (std::size_t k = 0; k < ticks; ++k) {
        const DenseSolveStats& x = stats[k];
        const double worst = *std::max_element(us.begin() + static_cast<std::ptrdiff_t>(k * kPasses),
                                               us.begin() + static_cast<std::ptrdiff_t>((k + 1) * kPasses));
        std::fprintf(f, "%zu,%d,%.3f,%.3f,%.3f,%.3f,%d,%s,%d,%d,%d,%d,%d,%d,%d,%d,%.3g,%d,%d,%d,%.3f,%d,%d,%d\n", k, seq.ticks[k].qp,
                     best[k], median[k], raw[k], worst, iterations[k], ToString(status[k]), x.warm_kept,
                     x.warm_appends, x.warm_removals, x.appends, x.removals, x.rebuilds, x.dependent,
                     x.working_set, gap[k], x.seeded, x.subproblems, x.batch_rounds, charged[k], x.free_form, x.form_switches, x.saturated);
      }
      std::fclose(f);
    }
  }
}

BENCHMARK(BM_DenseClosedLoop)->ArgsProduct({{10, 20, 50, 100, 200}, {1, 0}})->ArgNames({"N", "batch"})
    ->Iterations(1)->Unit(benchmark::kMillisecond);

// The constrained ticks of the closed-loop sequence (those whose solve changes the working set),
// each re-solved from the solver state the sequence left it in (a copy), back to back: the
// algorithm's cost on the hard ticks with hot caches, for profiling (perf record) and for the
// cost per working-set change (us_per_change) that the iteration cap's bound is checked against.
void BM_DenseHardTicks(benchmark::State& state) {
  const int horizon = static_cast<int>(state.range(0));
  const QpSequence& seq = ClosedLoopSequence(horizon);
  std::vector<DenseQpSolver> snapshots;  // solver state before each hard tick
  std::vector<std::size_t> ticks;
  {
    std::vector<DenseQpSolver> solvers(seq.problems.size());
    for (std::size_t i = 0; i < seq.problems.size(); ++i) solvers[i].Setup(seq.problems[i]);
    std::vector<ActiveSide> warm(static_cast<std::size_t>(seq.problems[0].dims().constraints()));
    int last = -1;
    for (std::size_t k = 0; k < seq.ticks.size(); ++k) {
      const QpSequenceTick& t = seq.ticks[k];
      DenseQpSolver& s = solvers[static_cast<std::size_t>(t.qp)];
      s.UpdateVectors(t.g, t.lb, t.ub, t.lbA, t.ubA);
      if (last >= 0) ShiftActiveSetInto(solvers[static_cast<std::size_t>(last)], s, seq.stage_vars, seq.stage_rows, warm);
      last = t.qp;
      DenseQpSolver before = s;
      const QpResult r = s.Solve();
      const DenseSolveStats& x = s.last_stats();
      if (r.iterations + x.warm_appends + x.warm_removals > 0 && snapshots.size() < (horizon > 50 ? 100u : 2000u)) {
        snapshots.push_back(std::move(before));
        ticks.push_back(k);
      }
    }
  }
  if (snapshots.empty()) {
    state.SkipWithError("no constrained tick");
    return;
  }
  std::vector<DenseQpSolver> work = snapshots;
  long changes = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    work[i] = snapshots[i];
    const auto t0 = std::chrono::steady_clock::now();
    const QpResult r = work[i].Solve();
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    const DenseSolveStats& x = work[i].last_stats();
    changes += r.iterations + x.warm_appends + x.warm_removals;
    benchmark::DoNotOptimize(work[i].solution().data());
    i = (i + 1) % snapshots.size();
  }
  state.counters["hard_ticks"] = static_cast<double>(snapshots.size());
  state.counters["changes_per_solve"] = static_cast<double>(changes) / static_cast<double>(state.iterations());
  state.counters["us_per_change"] = benchmark::Counter(static_cast<double>(changes) * 1e-6,
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

BENCHMARK(BM_DenseHardTicks)->ArgName("N")->Arg(20)->Arg(200)->UseManualTime()->Unit(benchmark::kMicrosecond);

void Horizons(benchmark::internal::Benchmark* b) {
  for (int v : {kBox, kRowsAndSoft}) {
    for (int n : {10, 20, 50, 100, 200}) b->Args({n, v});
  }
  b->ArgNames({"N", "rows"});
}

BENCHMARK(BM_Dense)->Apply(Horizons)->Iterations(4 * kTicks)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DenseIteration)->Apply(Horizons)->Iterations(kTicks)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HessianVector)->ArgName("N")->Arg(10)->Arg(20)->Arg(50)->Arg(100)->Arg(200)
    ->Iterations(4 * kTicks)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Unconstrained)->ArgName("N")->Arg(10)->Arg(20)->Arg(50)->Arg(100)->Arg(200)
    ->Iterations(4 * kTicks)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Ipopt)->Args({20, kBox})->Iterations(200)->ArgNames({"N", "rows"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Ipopt)->Args({200, kBox})->Iterations(10)->ArgNames({"N", "rows"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace rigmpc
