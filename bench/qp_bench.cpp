// The QP solvers on synthetic condensed-MPC closed-loop sequences (qp_synthetic.hpp): per-solve
// time of the dense solver (warm-started from the shifted previous active set, as the MPC runs it)
// at N in {10, 20, 50, 100, 200}, its floors (one Hessian-vector product, the unconstrained solve),
// its cost per active-set iteration, and Ipopt at N = 20 and 200. Per-solve statistics are in the
// counters: median_us, p99_us, max_us, iterations (mean), active_ticks (fraction constrained).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <map>
#include <string>
#include <vector>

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
