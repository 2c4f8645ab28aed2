// Closed-loop simulation speed: emulated ticks per second of the whole tick loop (emulator, estimator,
// controller, supervisor, record sink) with the fast clock, per controller. `rigmpc compare` runs
// every scenario this way; the target is >= 100,000 ticks/s.
//   ninja -C build rigmpc_bench && build/bench/rigmpc_bench --benchmark_filter=ClosedLoop
#include <benchmark/benchmark.h>

#include <string>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"

namespace rigmpc {
namespace {

void BM_ClosedLoop(benchmark::State& state, const std::string& controller, const std::string& scenario) {
  const std::string dir = RIGMPC_SOURCE_DIR "/config/";
  const RigConfigFile rig = LoadRigConfig(dir + "rig.yaml");
  const SimulationSetup setup = LoadSimulationSetup(dir + "rig.yaml", dir + "emulator.yaml");
  const Scenario sc = LoadScenario(dir + "scenarios/" + scenario + ".yaml");
  const auto c = MakeController(controller, rig);
  long ticks = 0;
  for (auto _ : state) {
    const SimulationRun run = Simulate(*c, setup, sc);
    benchmark::DoNotOptimize(run.records.data());
    ticks += run.loop.ticks;
  }
  state.counters["ticks_per_s"] = benchmark::Counter(static_cast<double>(ticks), benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_ClosedLoop, pi, std::string("pi"), std::string("steps_large"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoop, pi_report, std::string("pi_report"), std::string("steps_large"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoop, lqr, std::string("lqr"), std::string("steps_large"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoop, lqi, std::string("lqi"), std::string("steps_large"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoop, lqi_brakes, std::string("lqi"), std::string("brake_profiles"))
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rigmpc
