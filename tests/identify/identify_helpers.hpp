#pragma once
// Shared by the identification tests: run the report's experiments on the emulator.
#include <array>
#include <string>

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

/// One step experiment on a fresh emulator (from rest).
inline IdentifiedStep RunOnEmulator(const EmulatorConfig& cfg, const StepExperiment& e, double ts = 0.005) {
  RigEmulator emu(cfg, ts);
  EmulatorPlant plant(emu);
  return IdentifyStep(plant, ts, e);
}

/// The steady speed of motor `motor` alone held at u from rest for `seconds`.
inline double SteadySpeed(const EmulatorConfig& cfg, int motor, double u, double seconds = 15.0, double ts = 0.005) {
  RigEmulator emu(cfg, ts);
  const long n = std::lround(seconds / ts);
  for (long k = 0; k < n; ++k) emu.Step(RigCommand{motor == 1 ? u : 0.0, motor == 2 ? u : 0.0, 0.0, true});
  return emu.speed();
}

}  // namespace rigmpc::test
