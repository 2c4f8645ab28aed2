#pragma once
// Closed-loop runs on the in-process emulator: the tick loop of control/ with the emulator plant
// and the fast clock. Every closed-loop test, `rigmpc compare` and the benchmarks use this.

#include <optional>
#include <vector>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/control/supervisor.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"
#include "rigmpc/model/tick_record.hpp"

namespace rigmpc {

struct SimulationSetup {
  PlantConfig plant;
  EstimatorConfig estimator;
  SupervisorConfig supervisor;
  EmulatorConfig emulator;
  std::optional<LearntPlant> learnt;  // the estimator starts from it (SpeedEstimator::set_learnt_prior)
};

/// The shipped config/rig.yaml and config/emulator.yaml under `source_dir`.
SimulationSetup LoadSimulationSetup(const std::string& rig_yaml, const std::string& emulator_yaml);
/// The same from a loaded (possibly overridden) rig config.
SimulationSetup LoadSimulationSetup(const RigConfigFile& rig, const std::string& emulator_yaml);
/// ... with an emulator config at hand (a plant of a family).
SimulationSetup LoadSimulationSetup(const RigConfigFile& rig, const EmulatorConfig& emulator);

struct SimulationRun {
  std::vector<TickRecord> records;
  LoopResult loop;
  long disturbance_changes{0};  // steps of d the estimator's step detector took
  LearntPlant learnt;           // the delay, friction structure and size the estimator ended with
};

/// Runs `controller` on `scenario` against a fresh emulator (fast clock). The estimator's friction
/// model follows controller.uses_friction_model().
SimulationRun Simulate(Controller& controller, const SimulationSetup& setup, const Scenario& scenario);


}  // namespace rigmpc
