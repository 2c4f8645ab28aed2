#pragma once
// Runs a controller on the emulator behind a FaultPlant (the scenario's `faults:`), with the fast
// clock, and keeps every record (tests/faults and tests/soak).

#include <memory>
#include <string>
#include <vector>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/io/fault_plant.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::testing {

struct FaultRig {
  RigConfigFile rig;
  SimulationSetup setup;
  static FaultRig Load() {
    const std::string dir = RIGMPC_SOURCE_DIR;
    return {LoadRigConfig(dir + "/config/rig.yaml"),
            LoadSimulationSetup(dir + "/config/rig.yaml", dir + "/config/emulator.yaml")};
  }
};

struct FaultRunResult {
  std::vector<TickRecord> records;
  LoopResult loop;
  long dropped{};
  std::array<long, kFaultKinds> active{};
  long samples_altered{};
  long commands_altered{};
  RigCommand last_applied{};   // the command the emulator held last (after the safe stop)
};

inline FaultRunResult RunWithFaults(const FaultRig& rig, Controller& controller, const Scenario& scenario,
                                    RecordSink* extra_sink = nullptr, std::uint64_t seed = 1,
                                    StatusListener* status = nullptr) {
  const SimulationSetup& setup = rig.setup;
  EmulatorConfig ec = setup.emulator;
  ec.seed = seed;
  RigEmulator emulator(ec, setup.plant.ts);
  EmulatorPlant inner(emulator);
  FaultPlantOptions fo;
  fo.ts = setup.plant.ts;
  fo.seed = seed;
  fo.dead_zone = {setup.plant.motors[0].dead_zone, setup.plant.motors[1].dead_zone};
  FaultPlant plant(inner, scenario.faults, fo);
  ClosedLoop loop(setup.plant, setup.estimator, setup.supervisor, controller);
  LoopOptions opt;
  opt.clock = ClockMode::kFast;
  opt.truth = &emulator;
  opt.status = status;
  VectorSink sink(static_cast<std::size_t>(scenario.Ticks(setup.plant.ts)) + 1000);
  struct Tee final : RecordSink {
    RecordSink* a;
    RecordSink* b;
    void Push(const TickRecord& r) noexcept override {
      a->Push(r);
      if (b) b->Push(r);
    }
  } tee;
  tee.a = &sink;
  tee.b = extra_sink;
  FaultRunResult out;
  out.loop = loop.Run(plant, scenario, opt, tee);
  out.records = sink.records();
  out.dropped = sink.dropped();
  for (int i = 0; i < kFaultKinds; ++i) out.active[static_cast<std::size_t>(i)] = plant.active_ticks(static_cast<FaultKind>(i));
  out.samples_altered = plant.samples_altered();
  out.commands_altered = plant.commands_altered();
  out.last_applied = plant.applied_command();
  return out;
}

}  // namespace rigmpc::testing
