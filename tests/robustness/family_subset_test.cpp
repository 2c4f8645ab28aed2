// The closed-loop requirements on plants the controllers were not tuned for: the MPC, the PI and the
// LQI with the shipped config/rig.yaml on the corner plants and the first samples of
// config/plants/family.yaml (bench/robustness.hpp). The full family runs under the CTest label
// robustness_full (RobustnessFull.*).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <string>

#include "rigmpc/bench/robustness.hpp"
#include "rigmpc/bench/scenario_files.hpp"

namespace rigmpc {
namespace {

const std::string kSource = RIGMPC_SOURCE_DIR;

struct FamilyRun {
  PlantFamily family;
  RobustnessResult result;
  std::map<std::string, ControllerSummary> summary;
};

FamilyRun RunFamily(int samples, int stated_delay = 0) {
  FamilyRun run;
  run.family = LoadPlantFamily(kSource + "/config/plants/family.yaml", samples);
  RobustnessOptions o;
  o.rig_config = kSource + "/config/rig.yaml";
  o.stated_delay_ticks = stated_delay;
  o.scenarios = ScenarioFiles(o.rig_config, "test", true);
  o.jobs = 2;
  run.result = RunRobustness(run.family, o);
  run.summary = Summarize(run.result);
  return run;
}

// The subset of the default suite: the 6 corner plants and 4 samples.
const FamilyRun& Subset() {
  static const FamilyRun run = RunFamily(4);
  return run;
}

std::string Failures(const FamilyRun& run, const std::string& controller, const std::string& requirement) {
  std::string out;
  for (const RobustnessVerdict& v : run.result.verdicts)
    if (v.controller == controller && !v.pass.at(requirement)) out += " " + run.family.plants[v.plant].name;
  return out;
}

void ExpectFamilyTargets(const FamilyRun& run, double rate) {
  const ControllerSummary& mpc = run.summary.at("mpc");
  for (const char* r : {"R1", "overshoot", "R4"})
    EXPECT_GE(mpc.pass_rate.at(r), rate) << r << " failed on" << Failures(run, "mpc", r);
  for (const char* r : {"no_limit_cycle", "R3", "R5"})
    EXPECT_EQ(mpc.pass_rate.at(r), 1.0) << r << " failed on" << Failures(run, "mpc", r);
  EXPECT_LT(mpc.worst.at("settling_s"), 0.8);
}

TEST(RobustnessSubset, MpcMeetsTheRequirementsOnPlantsItWasNotTunedFor) {
  ExpectFamilyTargets(Subset(), 0.9);
}

TEST(RobustnessSubset, MpcBeatsBothBaselinesOnBrakesAndMatchesTheLqiElsewhere) {
  const auto& s = Subset().summary;
  for (const char* m : {"recovery_s", "peak_dev"}) {
    EXPECT_LT(s.at("mpc").median.at(m), s.at("lqi").median.at(m)) << m;
    EXPECT_LT(s.at("mpc").median.at(m), s.at("pi").median.at(m)) << m;
  }
  for (const char* m : {"settling_s", "overshoot_pct", "rms_noise", "gain_db", "phase_deg", "motor2_headroom"})
    EXPECT_LE(s.at("mpc").median.at(m), s.at("lqi").median.at(m) * 1.05 + 1e-9) << m;
}

TEST(RobustnessFull, DISABLED_TheWholeFamily) {
  ExpectFamilyTargets(RunFamily(-1), 0.95);
}

TEST(RobustnessFull, DISABLED_TheWholeFamilyWithAStatedDelayOfTwoTicks) {
  ExpectFamilyTargets(RunFamily(-1, 2), 0.95);
}

}  // namespace
}  // namespace rigmpc
