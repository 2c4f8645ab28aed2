// The sparse MPC's numeric factorization of its KKT matrix: the replay of ldl_numeric's arithmetic
// on the pattern recorded at Setup (what SparseQpSolver::Solve uses) against SuiteSparse's
// ldl_numeric itself, which re-derives every row's pattern from the elimination tree at each call.
// The same matrix (the last iterate of one closed-loop solve), N = 100 and 1000.
//   ninja -C build rigmpc_bench && build/bench/rigmpc_bench --benchmark_filter=SparseFactor
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/mpc/sparse_mpc.hpp"

namespace rigmpc {
namespace {

void BM_SparseFactor(benchmark::State& state) {
  const RigConfigFile rig = LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml");
  MpcConfig c = ParseMpcConfig(rig.root["mpc"]);
  c.backend = "sparse";
  c.horizon = static_cast<int>(state.range(0));
  SparseMpc mpc(rig.plant, c);
  mpc.Reset(0.0);
  const std::vector<double> r(static_cast<std::size_t>(c.horizon), 4.0);  // a step: bounds active
  const double v_prev[2] = {0.0, 0.0};
  mpc.Solve(0.0, 0.0, r, v_prev);
  SparseQpSolver& solver = mpc.solver(Region::kPositive);
  const bool library = state.range(1) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(solver.FactorAtLastIterate(library));
  state.counters["kkt_dimension"] = solver.kkt_dimension();
  state.counters["factor_nonzeros"] = solver.factor_nonzeros();
}
BENCHMARK(BM_SparseFactor)
    ->ArgsProduct({{100, 1000}, {0, 1}})
    ->ArgNames({"N", "ldl_numeric"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace rigmpc
