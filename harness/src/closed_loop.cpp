#include "rigmpc/harness/closed_loop.hpp"

#include "rigmpc/control/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {

SimulationSetup LoadSimulationSetup(const std::string& rig_yaml, const std::string& emulator_yaml) {
  return LoadSimulationSetup(LoadRigConfig(rig_yaml), emulator_yaml);
}

SimulationSetup LoadSimulationSetup(const RigConfigFile& rig, const std::string& emulator_yaml) {
  return LoadSimulationSetup(rig, LoadEmulatorConfig(emulator_yaml));
}

SimulationSetup LoadSimulationSetup(const RigConfigFile& rig, const EmulatorConfig& emulator) {
  SimulationSetup s;
  s.plant = rig.plant;
  s.estimator = ParseEstimatorConfig(rig.root["estimator"]);
  s.supervisor = ParseSupervisorConfig(rig.root["supervisor"]);
  s.emulator = emulator;
  return s;
}

SimulationRun Simulate(Controller& controller, const SimulationSetup& setup, const Scenario& scenario) {
  RigEmulator emulator(setup.emulator, setup.plant.ts);
  EmulatorPlant plant(emulator);
  ClosedLoop loop(setup.plant, setup.estimator, setup.supervisor, controller);
  loop.estimator().set_learnt_prior(setup.learnt);
  LoopOptions opt;
  opt.clock = ClockMode::kFast;
  opt.truth = &emulator;
  // The scenario's ticks plus a safe-stop ramp.
  VectorSink sink(static_cast<std::size_t>(scenario.Ticks(setup.plant.ts)) + 1000);
  SimulationRun run;
  run.loop = loop.Run(plant, scenario, opt, sink);
  run.records = sink.records();
  run.disturbance_changes = loop.estimator().changes();
  run.learnt = loop.estimator().learnt();
  return run;
}

}  // namespace rigmpc
