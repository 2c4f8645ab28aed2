// One SpeedEstimator::Update (ns): the real-time cost of the estimator per 5 ms tick.
//   ninja -C build rigmpc_bench && build/bench/rigmpc_bench --benchmark_filter=Estimator
#include <benchmark/benchmark.h>

#include <vector>

#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {
namespace {

struct Samples {
  std::vector<EstimatorSample> s;
};

// A recorded emulator run (so the benchmark sees realistic innovations, a brake step included).
Samples Record(const PlantConfig& plant) {
  RigEmulator emu(LoadEmulatorConfig(RIGMPC_SOURCE_DIR "/config/emulator.yaml"), plant.ts);
  emu.SetSpeed(3.0);
  Samples out;
  for (int k = 0; k < 4096; ++k) {
    emu.Step(RigCommand{1.2, 0.0, k > 2048 ? 0.3 : 0.0, true});
    const RigMeasurement m = emu.Measure();
    EstimatorSample s;
    s.speed = m.speed;
    s.speed_valid = true;
    s.t = m.t;
    s.position_valid = true;
    s.pos1 = m.pos1;
    s.pos2 = m.pos2;
    out.s.push_back(s);
  }
  return out;
}

void Run(benchmark::State& state, KalmanGainMode mode, bool fuse) {
  const RigConfigFile rig = LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml");
  EstimatorConfig c = ParseEstimatorConfig(rig.root["estimator"]);
  c.gain = mode;
  c.position.enabled = fuse;
  SpeedEstimator est(rig.plant, c);
  const Samples rec = Record(rig.plant);
  est.Reset(3.0);
  std::size_t i = 0;
  for (auto _ : state) {
    if (i == rec.s.size()) {
      i = 0;
      est.Reset(3.0);  // the time stamps start over
    }
    benchmark::DoNotOptimize(est.Update(rec.s[i++], 1.2, 0.0));
    benchmark::DoNotOptimize(est.speed());
  }
}

void BM_EstimatorUpdateSteadyState(benchmark::State& s) { Run(s, KalmanGainMode::kSteadyState, false); }
void BM_EstimatorUpdateTimeVarying(benchmark::State& s) { Run(s, KalmanGainMode::kTimeVarying, false); }
void BM_EstimatorUpdateFused(benchmark::State& s) { Run(s, KalmanGainMode::kSteadyState, true); }
BENCHMARK(BM_EstimatorUpdateSteadyState);
BENCHMARK(BM_EstimatorUpdateTimeVarying);
BENCHMARK(BM_EstimatorUpdateFused);

}  // namespace
}  // namespace rigmpc

// rigmpc_bench links benchmark::benchmark (not benchmark_main), so one bench file holds main();
// a second bench file must not add another (or bench/CMakeLists.txt switches to benchmark_main).

