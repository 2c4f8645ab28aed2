#pragma once
// Shared by the identification tests: run the report's experiments on the emulator.
#include <array>
#include <stdexcept>
#include <string>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/open_loop.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/identify_experiment.hpp"
#include "rigmpc/model/plant_config.hpp"

namespace rigmpc::test {

inline std::string SourcePath(const std::string& relative) { return std::string(RIGMPC_SOURCE_DIR) + "/" + relative; }

/// The default emulator, config/emulator.yaml: the calibration with motor 1's command map that gives
/// the report's four models and the validation's A0 near 30 (docs/identify.md).
inline EmulatorConfig RepoEmulatorConfig() { return LoadEmulatorConfig(SourcePath("config/emulator.yaml")); }

/// An open-loop scenario on a fresh emulator (from rest) through the tick loop, with config/rig.yaml's
/// estimator and supervisor as `rigmpc identify` runs it; the log of its fresh samples.
inline IdentLog RunExperiment(const EmulatorConfig& cfg, const Scenario& scenario, double ts = 0.005) {
  const SimulationSetup s = LoadSimulationSetup(SourcePath("config/rig.yaml"), SourcePath("config/emulator.yaml"));
  OpenLoopSetup setup{s.plant, s.estimator, s.supervisor};
  setup.plant.ts = ts;
  RigEmulator emu(cfg, ts);
  EmulatorPlant plant(emu);
  IdentLogSink sink(static_cast<std::size_t>(scenario.Ticks(ts)) + 16);
  LoopOptions lo;
  lo.clock = ClockMode::kFast;
  const LoopResult r = RunOpenLoop(plant, scenario, setup, lo, sink);
  if (r.reason != StopReason::kScenarioEnd) throw std::runtime_error(scenario.name + ": " + r.message);
  return sink.log();
}

/// One step experiment on a fresh emulator (from rest), fitted.
inline IdentifiedStep RunOnEmulator(const EmulatorConfig& cfg, const StepExperiment& e, double ts = 0.005,
                                    IdentLog* log_out = nullptr) {
  const IdentLog log = RunExperiment(cfg, StepExperimentScenario(e), ts);
  if (log_out) *log_out = log;
  return FitStepExperiment(log, e, ts);
}

/// The static sweep on a fresh emulator, read.
inline StaticCharacteristic RunStaticOnEmulator(const EmulatorConfig& cfg, const StaticExperiment& e) {
  return ReadStaticCharacteristic(RunExperiment(cfg, StaticExperimentScenario(e)), e);
}

/// The steady speed of motor `motor` alone held at u from rest for `seconds`.
inline double SteadySpeed(const EmulatorConfig& cfg, int motor, double u, double seconds = 15.0, double ts = 0.005) {
  RigEmulator emu(cfg, ts);
  const long n = std::lround(seconds / ts);
  for (long k = 0; k < n; ++k) emu.Step(RigCommand{motor == 1 ? u : 0.0, motor == 2 ? u : 0.0, 0.0, true});
  return emu.speed();
}

}  // namespace rigmpc::test
