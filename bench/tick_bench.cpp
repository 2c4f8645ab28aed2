// One whole controller tick of the MPC at its default N = 20 (target: <= 2 us median):
// estimator update, steady-state targets, QP build and solve, supervisor limits. Timed by the tick
// loop itself (control/run_loop.cpp, the `solve_us` of each TickRecord: from before the estimator
// update to after the supervisor's LimitCommand), on closed-loop runs of every requirement
// scenario (config/scenarios/*.yaml) against the emulator with the fast clock. The emulator is
// deterministic, so each pass repeats the same ticks; a tick's time is its minimum over the
// passes (as in qp_bench's DenseClosedLoop), the counters give the distribution over the ticks,
// raw_* the first pass alone.
//   ninja -C build rigmpc_bench && build/bench/rigmpc_bench --benchmark_filter=WholeTick
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/harness/percentile.hpp"
#include "rigmpc/harness/scenario_files.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"

namespace rigmpc {
namespace {

void BM_WholeTick(benchmark::State& state) {
  const std::string dir = RIGMPC_SOURCE_DIR "/config/";
  const SimulationSetup setup = LoadSimulationSetup(dir + "rig.yaml", dir + "emulator.yaml");
  MpcConfig mpc = ParseMpcConfig(LoadRigConfig(dir + "rig.yaml").root["mpc"]);
  mpc.horizon = static_cast<int>(state.range(0));
  std::vector<Scenario> scenarios;
  for (const auto& f : ScenarioFiles(dir + "rig.yaml", "tick_bench", false)) scenarios.push_back(LoadScenario(f));
  constexpr int kPasses = 5;
  std::vector<double> best, raw;
  for (auto _ : state) {
    for (int pass = 0; pass < kPasses; ++pass) {
      MpcController controller(setup.plant, mpc);
      std::size_t i = 0;
      for (const Scenario& sc : scenarios) {
        const SimulationRun run = Simulate(controller, setup, sc);
        for (const TickRecord& r : run.records) {
          if (!std::isfinite(r.solve_us)) continue;
          if (pass == 0) {
            raw.push_back(r.solve_us);
            best.push_back(r.solve_us);
          } else if (i < best.size()) {
            best[i] = std::min(best[i], r.solve_us);
          }
          ++i;
        }
      }
    }
  }
  PutMedianP99Max(state.counters, "", best, "_us");
  PutMedianP99Max(state.counters, "raw_", raw, "_us");
  state.counters["ticks"] = static_cast<double>(best.size());
}

BENCHMARK(BM_WholeTick)->ArgName("N")->Arg(20)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rigmpc
