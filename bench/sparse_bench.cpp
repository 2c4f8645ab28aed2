// The horizon scaling study (docs/sparse.md): per-tick MPC solve time of the sparse
// form (SparseMpc, SuiteSparse interior point) against the condensed form on the dense active-set
// and the Ipopt backends, at N = 10 ... 1000, on one closed-loop tick sequence.
//
// The sequence: the sparse MPC (N = 20, rate and soft limits off, the shipped weights) in closed
// loop with the region's linear model over 2 s: steps 0 -> 6 -> -6 -> 2 V, then a 4 Hz sine around
// 3 V, a -0.6 V brake step at 1.9 s. Each tick's inputs (x0, d, the reference preview of length N,
// v_prev) are recorded once and replayed to every backend and horizon, so all of them solve the
// same MPC problems; the condensed MPC warm-starts from its previous tick as in the loop.
//
// Each benchmark is one pass over the sequence (Iterations(1)); counters per tick (thread CPU
// time, see ThreadCpuMicros): median_us,
// p99_us, max_us, iterations_median, failures (status not solved). Dense and Ipopt stop where a
// pass exceeds the time budget (kBudgetSeconds): larger N are not registered for them.
//
//   rigmpc_bench --benchmark_filter=BM_MpcHorizon --benchmark_format=json > out/sparse.json
//   python3 bench/sparse_scaling.py out/sparse.json   # table, exponents, crossover, plot
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "rigmpc/harness/percentile.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/condensed_mpc.hpp"
#include "rigmpc/mpc/sparse_mpc.hpp"

namespace rigmpc {
namespace {

constexpr int kTicks = 400;  // 2 s at 5 ms
constexpr double kPi = 3.14159265358979323846;

struct TickInputs {
  double x0{}, d{}, v_prev[2]{};
  double t0{};  // time of the tick: the preview is r(t0 + (i + 1) Ts)
};

double Reference(double time) {
  if (time < 0.1) return 0.0;
  if (time < 0.6) return 6.0;
  if (time < 1.1) return -6.0;
  if (time < 1.6) return 2.0;
  return 3.0 + std::sin(2 * kPi * 4.0 * time);
}

const std::vector<TickInputs>& Sequence() {
  static const std::vector<TickInputs> seq = [] {
    const PlantConfig plant = ReportPlantConfig();
    MpcConfig c;
    c.horizon = 20;
    SparseMpc mpc(plant, c);
    std::vector<TickInputs> out;
    std::vector<double> r(20);
    double x = 0.0, v_prev[2] = {0.0, 0.0};
    mpc.Reset(x);
    for (int k = 0; k < kTicks; ++k) {
      TickInputs t;
      t.t0 = k * plant.ts;
      t.x0 = x;
      t.d = t.t0 > 1.9 ? -0.6 : 0.0;
      t.v_prev[0] = v_prev[0];
      t.v_prev[1] = v_prev[1];
      out.push_back(t);
      for (int i = 0; i < 20; ++i) r[static_cast<std::size_t>(i)] = Reference(t.t0 + (i + 1) * plant.ts);
      const MpcStep& s = mpc.Solve(x, t.d, r, v_prev);
      const DiscreteScalarModel& m = mpc.model(s.region);
      x = m.Ad * x + m.Bd(0) * (s.v[0] + t.d) + m.Bd(1) * s.v[1];
      v_prev[0] = s.v[0];
      v_prev[1] = s.v[1];
    }
    return out;
  }();
  return seq;
}

// The calling thread's CPU time: the project machine is shared (load ~10 on 2 cores), and wall
// time would mostly measure the other processes' time slices.
double ThreadCpuMicros() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

template <typename Mpc>
void RunSequence(benchmark::State& state, Mpc& mpc, int N) {
  const PlantConfig plant = ReportPlantConfig();
  const std::vector<TickInputs>& seq = Sequence();
  std::vector<double> r(static_cast<std::size_t>(N));
  std::vector<double> us, iters;
  us.reserve(seq.size());
  iters.reserve(seq.size());
  int failures = 0;
  for (auto _ : state) {
    mpc.Reset(seq.front().x0);
    for (const TickInputs& t : seq) {
      for (int i = 0; i < N; ++i) r[static_cast<std::size_t>(i)] = Reference(t.t0 + (i + 1) * plant.ts);
      const double start = ThreadCpuMicros();
      const MpcStep& s = mpc.Solve(t.x0, t.d, r, t.v_prev);
      const double stop = ThreadCpuMicros();
      benchmark::DoNotOptimize(s.v[0]);
      us.push_back(stop - start);
      iters.push_back(s.qp.iterations);
      failures += s.qp.status == QpStatus::kSolved ? 0 : 1;
    }
  }
  PutMedianP99Max(state.counters, "", us, "_us");
  state.counters["iterations_median"] = Percentile(iters, 0.5, 0.0);
  state.counters["failures"] = failures;
  state.counters["horizon"] = N;
}

void BM_MpcHorizon(benchmark::State& state, const std::string& backend) {
  const int N = static_cast<int>(state.range(0));
  const PlantConfig plant = ReportPlantConfig();
  MpcConfig c;
  c.horizon = N;
  c.backend = backend;
  Sequence();  // recorded outside the timing
  if (backend == "sparse") {
    SparseMpc mpc(plant, c);
    RunSequence(state, mpc, N);
  } else {
    CondensedMpc mpc(plant, c);
    RunSequence(state, mpc, N);
  }
}

// Horizons per backend: all for sparse; dense and Ipopt up to where one pass (400 ticks, plus the
// condensed setup) stays within about a minute on the 2-core project machine.
const bool kRegistered = [] {
  const std::vector<int> horizons{10, 20, 50, 100, 200, 500, 1000};
  const struct {
    const char* backend;
    int max_horizon;
  } kBackends[] = {{"sparse", 1000}, {"dense", 500}, {"ipopt", 200}};
  for (const auto& b : kBackends) {
    auto* bm = benchmark::RegisterBenchmark((std::string("BM_MpcHorizon/") + b.backend).c_str(),
                                            BM_MpcHorizon, std::string(b.backend));
    for (int N : horizons)
      if (N <= b.max_horizon) bm->Arg(N);
    bm->Iterations(1)->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
}  // namespace rigmpc
