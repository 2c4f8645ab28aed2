#pragma once
// The shipped MPC, config and family (config/plants/family.yaml) on one named plant of the family:
// the closed-loop tests of one failure mode each.
#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rigmpc/control/metrics.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/harness/robustness.hpp"
#include "rigmpc/harness/scenario_files.hpp"
#include "rigmpc/model/plant_family.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"
#include "rigmpc/mpc/mpc_config.hpp"

namespace rigmpc::testing {

struct FamilyPlantRun {
  PlantKnobs knobs;  // what the family drew for the plant (the tests check what they rely on)
  SimulationRun run;
};

/// What the MPC is given each tick, for the tests that look inside the loop.
using TickWatch = std::function<void(const ControlInput&)>;

/// The MPC with a TickWatch on its input.
class WatchedMpc final : public Controller {
 public:
  WatchedMpc(MpcController& mpc, const TickWatch& watch) : mpc_(mpc), watch_(watch) {}
  std::string_view name() const noexcept override { return mpc_.name(); }
  int preview_length() const noexcept override { return mpc_.preview_length(); }
  bool uses_friction_model() const noexcept override { return mpc_.uses_friction_model(); }
  void Reset(double y0) noexcept override { mpc_.Reset(y0); }
  ControlOutput Compute(const ControlInput& in) noexcept override {
    watch_(in);
    return mpc_.Compute(in);
  }

 private:
  MpcController& mpc_;
  const TickWatch& watch_;
};

/// Runs `scenario` (a file of config/scenarios) on plant `name`, with `stated_delay` more ticks of
/// command delay on the plant and stated in the config, the rig config's values `overrides`
/// (KEY=VALUE, as `--set`), and `watch` on the MPC's input of every tick; the samples drawn with
/// `seed` (the family file's when negative); the estimator from `learnt` (an earlier run's) when
/// given; `unstated_delay` more ticks on the plant that the config does not state. Empty (and a
/// failure) when the family has no such plant.
inline std::optional<FamilyPlantRun> RunFamilyPlant(const std::string& name, const std::string& scenario,
                                                    int stated_delay = 0,
                                                    const std::vector<std::string>& overrides = {},
                                                    const TickWatch& watch = {}, long seed = -1,
                                                    const std::optional<LearntPlant>& learnt = std::nullopt,
                                                    int unstated_delay = 0) {
  const std::string source = RIGMPC_SOURCE_DIR;
  const PlantFamily family = LoadPlantFamily(source + "/config/plants/family.yaml", -1, seed);
  std::vector<ConfigOverride> set;
  for (const std::string& o : overrides) set.push_back(ParseConfigOverride(o));
  const RigConfigFile rig = LoadRigConfig(source + "/config/rig.yaml", set);
  for (FamilyPlant p : family.plants) {
    if (p.name != name) continue;
    p.emulator.command_delay_ticks += stated_delay + unstated_delay;
    SimulationSetup setup = LoadSimulationSetup(rig, p.emulator);
    setup.plant.command_delay_ticks += stated_delay;
    setup.learnt = learnt;
    MpcController mpc(setup.plant, ParseMpcConfig(rig.root["mpc"]));
    WatchedMpc watched(mpc, watch);
    Controller& controller = watch ? static_cast<Controller&>(watched) : mpc;
    return FamilyPlantRun{p.knobs, Simulate(controller, setup, LoadScenario(source + "/config/scenarios/" + scenario))};
  }
  ADD_FAILURE() << "no " << name << " in the family";
  return std::nullopt;
}

/// The metrics of a run of `scenario` (a file of config/scenarios), as `rigmpc robustness` takes them.
inline RunMetrics MetricsOf(const FamilyPlantRun& r, const std::string& scenario) {
  const Scenario sc = LoadScenario(std::string(RIGMPC_SOURCE_DIR) + "/config/scenarios/" + scenario);
  MetricsOptions mo;
  mo.ts = 0.005;
  return ComputeMetrics(r.run.records, sc, mo);
}

struct FamilyFileRun {
  PlantFamily family;
  RobustnessResult result;
};

/// The options of a robustness run of the MPC alone, with the rig config's values `overrides`
/// (KEY=VALUE, as `--set`).
inline RobustnessOptions MpcOnly(const std::vector<std::string>& overrides = {}) {
  RobustnessOptions o;
  o.controllers = {"mpc"};
  for (const std::string& s : overrides) o.overrides.push_back(ParseConfigOverride(s));
  return o;
}

/// `rigmpc robustness` on a family file of config/plants (its first `samples` samples, drawn with
/// `seed`, the file's when negative, and its corners) with the shipped rig config, every
/// requirement scenario, on 2 cores; the other options as given.
inline FamilyFileRun RunFamilyFile(const std::string& file, int samples, long seed = -1, RobustnessOptions o = {}) {
  const std::string source = RIGMPC_SOURCE_DIR;
  FamilyFileRun run;
  run.family = LoadPlantFamily(source + "/config/plants/" + file, samples, seed);
  o.rig_config = source + "/config/rig.yaml";
  o.scenarios = ScenarioFiles(o.rig_config, "test", true);
  o.jobs = 2;
  run.result = RunRobustness(run.family, o);
  return run;
}

/// Plants of a family run split by their drawn noise: the quiet ones (at most `held_noise` x the
/// calibrated tachometer noise), and of those the ones that kept the overshoot bound.
struct NoiseSplit {
  int quiet = 0;
  int quiet_in_bound = 0;
};

/// Expects no safe stop anywhere, every requirement on the quiet plants (the overshoot bound only
/// where `bound_held`) and every one but the bound on the others where `others_everywhere`.
inline NoiseSplit ExpectRequirementsByNoise(const FamilyFileRun& run, double held_noise, bool bound_held,
                                            bool others_everywhere) {
  NoiseSplit split;
  for (const RobustnessVerdict& v : run.result.verdicts) {
    const FamilyPlant& plant = run.family.plants[v.plant];
    const double noise = plant.knobs.at("noise");
    const bool quiet = noise <= held_noise;
    EXPECT_TRUE(v.stop.empty()) << plant.name << ": " << v.stop;
    for (const auto& [requirement, ok] : v.pass) {
      const bool bound = requirement == "overshoot";
      if (bound ? quiet && bound_held : quiet || others_everywhere) {
        EXPECT_TRUE(ok) << plant.name << " (noise x" << noise << "): " << requirement;
      }
    }
    if (quiet) {
      ++split.quiet;
      split.quiet_in_bound += v.pass.at("overshoot") ? 1 : 0;
    }
  }
  return split;
}

}  // namespace rigmpc::testing
