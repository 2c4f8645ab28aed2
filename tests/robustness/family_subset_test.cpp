// The closed-loop requirements on plants the controllers were not tuned for: the MPC, the PI and the
// LQI with the shipped config/rig.yaml on the corner plants and the first samples of
// config/plants/family.yaml (harness/robustness.hpp). The full family runs under the CTest label
// robustness_full (RobustnessFull.*).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>

#include "family_plant_run.hpp"
#include "rigmpc/harness/robustness.hpp"

namespace rigmpc {
namespace {

const std::string kSource = RIGMPC_SOURCE_DIR;

struct FamilyRun {
  PlantFamily family;
  RobustnessResult result;
  std::map<std::string, ControllerSummary> summary;
};

FamilyRun RunFamily(int samples, int stated_delay = 0, long seed = -1, RobustnessOptions o = {}) {
  o.stated_delay_ticks = stated_delay;
  testing::FamilyFileRun file = testing::RunFamilyFile("family.yaml", samples, seed, o);
  FamilyRun run{std::move(file.family), std::move(file.result), {}};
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

// What holds on every family run: every run reaches its scenario's end, the MPC uses motor 2 only
// where motor 1 is at its limit and settles every step within 0.8 s on most plants, it is at least
// as good as the LQI on the family's median of every metric and on the pass rate of every
// requirement, and below it on the median brake recovery and peak.
void ExpectFamilyClaims(const FamilyRun& run) {
  for (const RobustnessVerdict& v : run.result.verdicts)
    EXPECT_TRUE(v.stop.empty()) << run.family.plants[v.plant].name << " " << v.controller << ": " << v.stop;
  const ControllerSummary& mpc = run.summary.at("mpc");
  const ControllerSummary& lqi = run.summary.at("lqi");
  EXPECT_EQ(mpc.pass_rate.at("R5"), 1.0) << Failures(run, "mpc", "R5");
  for (const char* r : {"R1", "overshoot", "no_limit_cycle", "R3", "R4", "R5"})
    EXPECT_GE(mpc.pass_rate.at(r), lqi.pass_rate.at(r)) << r;
  for (const char* m : {"settling_s", "overshoot_pct", "rms_noise", "gain_db", "phase_deg", "motor2_headroom", "u_tv"})
    EXPECT_LE(mpc.median.at(m), lqi.median.at(m)) << m;
  for (const char* m : {"recovery_s", "peak_dev"}) EXPECT_LT(mpc.median.at(m), lqi.median.at(m)) << m;
  EXPECT_LT(mpc.median.at("settling_s"), 0.5);
  EXPECT_LT(mpc.median.at("rms_noise"), 1.5);
}

// The MPC's pass rates on a whole family: R1, no limit cycle and R3 on 95 % of the plants, R4 on `r4`.
void ExpectMpcPassRates(const FamilyRun& run, double r4) {
  const auto& mpc = run.summary.at("mpc").pass_rate;
  EXPECT_GE(mpc.at("R1"), 0.95) << Failures(run, "mpc", "R1");
  EXPECT_GE(mpc.at("no_limit_cycle"), 0.95) << Failures(run, "mpc", "no_limit_cycle");
  EXPECT_GE(mpc.at("R3"), 0.95) << Failures(run, "mpc", "R3");
  EXPECT_GE(mpc.at("R4"), r4) << Failures(run, "mpc", "R4");
}

TEST(RobustnessSubset, EveryCornerPlantAndFourSamples) {
  const FamilyRun& run = Subset();
  ASSERT_EQ(run.family.plants.size(), 10u);
  ExpectFamilyClaims(run);
}

TEST(RobustnessSubset, TheMpcHoldsTheCalibratedEmulatorsRequirements) {
  const FamilyRun& run = Subset();
  for (const RobustnessVerdict& v : run.result.verdicts) {
    if (run.family.plants[v.plant].name != "corner:calibrated" || v.controller != "mpc") continue;
    for (const auto& [r, ok] : v.pass) EXPECT_TRUE(ok) << r;
  }
}

// Each run counts the steps of d its step detector took: on the calibrated emulator the MPC's takes
// each of brake_steps' six brake steps once, and none in a scenario without a brake.
TEST(RobustnessSubset, EachRunCountsTheStepsOfDTaken) {
  const FamilyRun& run = Subset();
  int seen = 0;
  for (const RobustnessRun& r : run.result.runs) {
    if (run.family.plants[r.plant].name != "corner:calibrated" || r.controller != "mpc") continue;
    ++seen;
    if (r.scenario == "brake_steps") {
      EXPECT_EQ(r.disturbance_changes, 6);
    } else if (r.scenario != "brake_profiles") {
      EXPECT_EQ(r.disturbance_changes, 0) << r.scenario;
    }
  }
  EXPECT_EQ(seen, static_cast<int>(run.result.scenarios.size()));
}

// The rig the shipped config limit-cycled on (friction once on the shaft, stronger drives, back-EMF
// fading early) and the other structural corners: the estimator learns where the friction acts.
TEST(RobustnessSubset, TheMpcHoldsEveryRequirementOnTheFrictionCorners) {
  const FamilyRun& run = Subset();
  int seen = 0;
  for (const RobustnessVerdict& v : run.result.verdicts) {
    const std::string& name = run.family.plants[v.plant].name;
    if (v.controller != "mpc" ||
        (name != "corner:shaft_friction_strong" && name != "corner:high_stiction" && name != "corner:eddy_brake"))
      continue;
    ++seen;
    for (const auto& [r, ok] : v.pass) EXPECT_TRUE(ok) << name << ": " << r;
  }
  EXPECT_EQ(seen, 3);
}

// The second run on each plant (robustness --warm: the estimator starts from what demo learnt on
// it): every requirement the first run holds still holds, and fewer steps overshoot the bound.
RobustnessOptions Warm() {
  RobustnessOptions o;
  o.controllers = {"mpc"};
  o.warm_scenario = kSource + "/config/scenarios/demo.yaml";
  return o;
}

// The steps of `controller` past the overshoot bound, max(2 %, 0.025 V), over every plant and scenario.
int OvershootingSteps(const FamilyRun& run, const std::string& controller) {
  int n = 0;
  for (const RobustnessRun& r : run.result.runs) {
    if (r.controller != controller) continue;
    for (const StepMetric& s : r.metrics.steps)
      if (!WithinOvershootBound(s)) ++n;
  }
  return n;
}

TEST(RobustnessSubset, TheSecondRunOnEachPlantKeepsEveryRequirementAndOvershootsLess) {
  const FamilyRun warm = RunFamily(4, 0, -1, Warm());
  const auto& cold = Subset().summary.at("mpc").pass_rate;
  const auto& w = warm.summary.at("mpc").pass_rate;
  const int cold_steps = OvershootingSteps(Subset(), "mpc"), warm_steps = OvershootingSteps(warm, "mpc");
  std::printf("subset overshoot pass rate: %.2f cold, %.2f warm; steps past the bound %d, %d\n",
              cold.at("overshoot"), w.at("overshoot"), cold_steps, warm_steps);
  for (const auto& [r, rate] : w) EXPECT_GE(rate, cold.at(r)) << r << Failures(warm, "mpc", r);
  EXPECT_LT(warm_steps, cold_steps);
}

TEST(RobustnessSubset, AStalledOrLimitCyclingPlantIsCaught) {
  // The verdicts can fail: the PI, which crawls on small steps, fails R1 on every plant.
  EXPECT_EQ(Subset().summary.at("pi").pass_rate.at("R1"), 0.0);
  EXPECT_LT(Subset().summary.at("lqi").pass_rate.at("R5"), 0.5);
}

// Measured: R1 100 %, no limit cycle 100 %, R3 100 %, R4 100 %, R5 100 % (rigmpc robustness).
TEST(RobustnessFull, DISABLED_TheWholeFamily) {
  const FamilyRun run = RunFamily(-1);
  ExpectFamilyClaims(run);
  ExpectMpcPassRates(run, 0.95);
}

// Measured warm (robustness --warm): overshoot 79 % instead of 41 % (the shaft's unsmoothed peak),
// every other requirement 100 %.
TEST(RobustnessFull, DISABLED_TheWholeFamilyWarm) {
  const FamilyRun run = RunFamily(-1, 0, -1, Warm());
  ExpectMpcPassRates(run, 0.95);
  EXPECT_GE(run.summary.at("mpc").pass_rate.at("overshoot"), 0.75) << Failures(run, "mpc", "overshoot");
  EXPECT_EQ(run.summary.at("mpc").pass_rate.at("R5"), 1.0);
}

// The shipped draw is one of many of the same ranges: the claims hold on others too (seeds 1, 2, 3
// and 7: R4 96-100 %; 86-91 % with the friction's size learnt only downwards, docs/plant_family.md).
TEST(RobustnessFull, DISABLED_OtherDrawsOfTheFamily) {
  for (const long seed : {1L, 7L}) {
    const FamilyRun run = RunFamily(-1, 0, seed);
    SCOPED_TRACE("seed " + std::to_string(seed));
    ExpectFamilyClaims(run);
    ExpectMpcPassRates(run, 0.93);
  }
}

// Two more ticks of delay on every plant of the family: stated in the config (the estimator and the
// MPC predict through it), unstated and learnt (the shipped estimator), and unstated with the
// learning off (the loop only tolerates it).
FamilyRun RunUnstated(bool learn) {
  RobustnessOptions o;
  o.unstated_delay_ticks = 2;
  o.controllers = {"mpc"};
  if (!learn) o.overrides.push_back({"estimator.command_delay_std", "0"});
  return RunFamily(-1, 0, -1, o);
}

TEST(RobustnessFull, DISABLED_TheWholeFamilyWithAStatedDelayOfTwoTicks) {
  const FamilyRun stated = RunFamily(-1, 2);
  const FamilyRun learnt = RunUnstated(true);
  const FamilyRun unstated = RunUnstated(false);
  for (const RobustnessVerdict& v : stated.result.verdicts)
    EXPECT_TRUE(v.stop.empty()) << stated.family.plants[v.plant].name << " " << v.controller << ": " << v.stop;
  const auto& with = stated.summary.at("mpc").pass_rate;
  const auto& without = unstated.summary.at("mpc").pass_rate;
  const auto& found = learnt.summary.at("mpc").pass_rate;
  std::printf("2 more ticks of delay, MPC pass rates stated / learnt / unstated and not learnt: R1 %.2f / %.2f / %.2f, "
              "no limit cycle %.2f / %.2f / %.2f, R3 %.2f / %.2f / %.2f, R5 %.2f / %.2f / %.2f\n",
              with.at("R1"), found.at("R1"), without.at("R1"), with.at("no_limit_cycle"), found.at("no_limit_cycle"),
              without.at("no_limit_cycle"), with.at("R3"), found.at("R3"), without.at("R3"), with.at("R5"),
              found.at("R5"), without.at("R5"));
  EXPECT_GE(with.at("R1"), 0.95);  // measured 100 %
  EXPECT_GE(with.at("no_limit_cycle"), 0.9);  // measured 100 %
  EXPECT_GE(with.at("R3"), 0.8);   // measured 84 %: the brake ramps' tracking error, 2 ticks later
  // Measured 84 %: with 2 - 3 ticks to learn, the learnt delay's std falls before its mean has
  // arrived, and command steps stop counting as uncertain ticks early; the plants that fail have
  // three ticks, one beyond what the estimator learns (docs/plant_family.md; 88 % without the
  // delay hedge, item 16).
  EXPECT_GE(found.at("R1"), 0.8);
  EXPECT_GE(found.at("no_limit_cycle"), 0.8);  // measured 84 %
  EXPECT_GT(with.at("R1"), without.at("R1") + 0.1);
  EXPECT_GT(with.at("no_limit_cycle"), without.at("no_limit_cycle") + 0.1);
  EXPECT_GE(with.at("R5"), 0.95);
}

}  // namespace
}  // namespace rigmpc
