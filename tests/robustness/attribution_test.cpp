// Where the misses lie (harness/robustness_attribution.hpp): pass rates by knob group and the steps
// past the overshoot bound on the most plants, on a hand-made family and result.
#include <gtest/gtest.h>

#include <cmath>

#include "rigmpc/harness/robustness_attribution.hpp"

namespace rigmpc {
namespace {

// Plants 0..5 are samples (delay 0 or 1, friction 0.7 .. 1.2); plant 6 is a corner that sets no knob.
PlantFamily MakeFamily() {
  PlantFamily f;
  const double friction[] = {0.7, 0.8, 0.9, 1.0, 1.1, 1.2};
  for (int i = 0; i < 6; ++i)
    f.plants.push_back({"sample:" + std::to_string(i),
                        "",
                        {{"command_delay_ticks", i % 2}, {"friction", friction[i]}, {"noise", 1.0}},
                        {}});
  f.plants.push_back({"corner:calibrated", "", {}, {}});
  return f;
}

RobustnessVerdict Verdict(std::size_t plant, bool overshoot_ok, bool r3_ok) {
  RobustnessVerdict v;
  v.plant = plant;
  v.controller = "mpc";
  for (const std::string& r : RequirementNames()) v.pass[r] = true;
  v.pass["overshoot"] = overshoot_ok;
  v.pass["R3"] = r3_ok;
  return v;
}

// A run with one step 0 -> to at t, overshoot_pct past it.
RobustnessRun StepRun(std::size_t plant, const std::string& scenario, double t, double to, double overshoot_pct) {
  RobustnessRun r;
  r.plant = plant;
  r.controller = "mpc";
  r.scenario = scenario;
  r.metrics.steps.push_back({t, 0.0, to, 0.2, overshoot_pct, NAN, NAN});
  return r;
}

TEST(FailureAttribution, GroupsByValueOrAtTheMedianAndRanksTheKnobs) {
  const PlantFamily family = MakeFamily();
  RobustnessResult result;
  // Overshoot fails on every delayed plant (1, 3, 5) and on none other; R3 on the two with the most
  // friction (4: no delay, 5: delayed).
  for (std::size_t p = 0; p < 7; ++p) result.verdicts.push_back(Verdict(p, p % 2 == 0, p != 4 && p != 5));
  const FailureAttribution a = AttributeFailures(family, result, "mpc");

  ASSERT_EQ(a.by_requirement.count("overshoot"), 1u);
  EXPECT_EQ(a.by_requirement.count("R1"), 0u);  // passed everywhere: not attributed
  const std::vector<KnobSplit>& os = a.by_requirement.at("overshoot");
  ASSERT_EQ(os.size(), 2u);  // noise has one value only: left out
  EXPECT_EQ(os[0].knob, "command_delay_ticks");
  ASSERT_EQ(os[0].groups.size(), 2u);
  EXPECT_EQ(os[0].groups[0].label, "= 0");
  EXPECT_EQ(os[0].groups[0].plants, 3u);  // the corner carries no delay knob
  EXPECT_DOUBLE_EQ(os[0].groups[0].pass_rate, 1.0);
  EXPECT_EQ(os[0].groups[1].label, "= 1");
  EXPECT_DOUBLE_EQ(os[0].groups[1].pass_rate, 0.0);
  EXPECT_DOUBLE_EQ(os[0].spread, 1.0);
  // Six friction values: split at their median 0.95; 0.7, 0.8, 0.9 hold plants 0 and 2 passing.
  EXPECT_EQ(os[1].knob, "friction");
  ASSERT_EQ(os[1].groups.size(), 2u);
  EXPECT_EQ(os[1].groups[0].label, "< 0.95");
  EXPECT_EQ(os[1].groups[1].label, ">= 0.95");
  EXPECT_NEAR(os[1].groups[0].pass_rate, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(os[1].groups[1].pass_rate, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(os[1].spread, 1.0 / 3.0, 1e-12);

  const std::vector<KnobSplit>& r3 = a.by_requirement.at("R3");
  ASSERT_EQ(r3.size(), 2u);
  EXPECT_EQ(r3[0].knob, "friction");  // both misses in the upper half: 1 against 1/3
  EXPECT_NEAR(r3[0].spread, 2.0 / 3.0, 1e-12);
  EXPECT_EQ(r3[1].knob, "command_delay_ticks");  // one miss in each group
  EXPECT_NEAR(r3[1].spread, 0.0, 1e-12);
}

TEST(FailureAttribution, CountsThePlantsPastTheBoundPerStepMostFirst) {
  const PlantFamily family = MakeFamily();
  RobustnessResult result;
  for (std::size_t p = 0; p < 7; ++p) result.verdicts.push_back(Verdict(p, true, true));
  // 0 -> 1 V at 0.2 s: 3 % on plants 0, 1, 2 (past: 0.03 V), 2.4 % on 3 (0.024 V: within 0.025 V).
  for (std::size_t p = 0; p < 4; ++p) result.runs.push_back(StepRun(p, "steps_from_rest", 0.2, 1.0, p < 3 ? 3.0 : 2.4));
  // 0 -> 2 V at 0.5 s: 2.1 % (0.042 V) on plant 4 only; the other controller's runs do not count.
  result.runs.push_back(StepRun(4, "steps_small", 0.5, 2.0, 2.1));
  RobustnessRun lqi = StepRun(5, "steps_small", 0.5, 2.0, 9.0);
  lqi.controller = "lqi";
  result.runs.push_back(lqi);
  const FailureAttribution a = AttributeFailures(family, result, "mpc");
  EXPECT_TRUE(a.by_requirement.empty());
  ASSERT_EQ(a.overshoot_steps.size(), 2u);
  EXPECT_EQ(a.overshoot_steps[0].scenario, "steps_from_rest");
  EXPECT_EQ(a.overshoot_steps[0].plants, 3u);
  EXPECT_DOUBLE_EQ(a.overshoot_steps[0].t, 0.2);
  EXPECT_DOUBLE_EQ(a.overshoot_steps[0].to, 1.0);
  EXPECT_EQ(a.overshoot_steps[1].scenario, "steps_small");
  EXPECT_EQ(a.overshoot_steps[1].plants, 1u);
}

// A family whose plants carry one knob `k` with `values` (NaN: the plant does not carry it), and the
// verdicts: overshoot passes where `passes`.
struct OneKnob {
  PlantFamily family;
  RobustnessResult result;
  OneKnob(const std::vector<double>& values, const std::vector<bool>& passes) {
    for (std::size_t i = 0; i < values.size(); ++i) {
      PlantKnobs knobs;
      if (!std::isnan(values[i])) knobs["k"] = values[i];
      family.plants.push_back({"sample:" + std::to_string(i), "", knobs, {}});
      result.verdicts.push_back(Verdict(i, passes[i], true));
    }
  }
  std::vector<KnobGroup> Groups() const {
    const FailureAttribution a = AttributeFailures(family, result, "mpc");
    const auto it = a.by_requirement.find("overshoot");
    if (it == a.by_requirement.end() || it->second.empty()) return {};
    return it->second[0].groups;
  }
};

TEST(FailureAttribution, ThreeValuesAreGroupsAndFourAreSplitAtTheMedian) {
  const std::vector<KnobGroup> three = OneKnob({0, 0.5, 1, 1}, {true, false, false, true}).Groups();
  ASSERT_EQ(three.size(), 3u);
  EXPECT_EQ(three[1].label, "= 0.5");
  EXPECT_EQ(three[2].plants, 2u);
  EXPECT_DOUBLE_EQ(three[2].pass_rate, 0.5);
  // Five plants, four values: the median is the middle value itself, 0.5, in the upper group.
  const std::vector<KnobGroup> four = OneKnob({0, 0.25, 0.5, 1, 2}, {true, true, false, false, true}).Groups();
  ASSERT_EQ(four.size(), 2u);
  EXPECT_EQ(four[0].label, "< 0.5");
  EXPECT_DOUBLE_EQ(four[0].at, 0.5);
  EXPECT_EQ(four[0].plants, 2u);
  EXPECT_DOUBLE_EQ(four[0].pass_rate, 1.0);
  EXPECT_EQ(four[1].label, ">= 0.5");
  EXPECT_EQ(four[1].plants, 3u);
  EXPECT_NEAR(four[1].pass_rate, 1.0 / 3.0, 1e-12);
}

TEST(FailureAttribution, AMedianAtTheSmallestValueSplitsFromAbove) {
  // More than half the plants at 0: "< 0" would be empty, the knob lost though it tells the failing
  // plants (those above 0) apart exactly.
  const std::vector<KnobGroup> g =
      OneKnob({0, 0, 0, 0, 1, 2, 3}, {true, true, true, true, false, false, false}).Groups();
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0].label, "<= 0");
  EXPECT_EQ(g[0].plants, 4u);
  EXPECT_DOUBLE_EQ(g[0].pass_rate, 1.0);
  EXPECT_EQ(g[1].label, "> 0");
  EXPECT_EQ(g[1].plants, 3u);
  EXPECT_DOUBLE_EQ(g[1].pass_rate, 0.0);
}

TEST(FailureAttribution, OnlyThePlantsCarryingAFiniteValueCount) {
  // Plant 2 carries no value (a corner that does not set it) and plant 3 a NaN: neither is grouped.
  const std::vector<KnobGroup> g = OneKnob({0, 1, NAN, NAN, 1}, {true, false, false, false, false}).Groups();
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0].plants + g[1].plants, 3u);
  EXPECT_DOUBLE_EQ(g[0].pass_rate, 1.0);
  EXPECT_DOUBLE_EQ(g[1].pass_rate, 0.0);
  OneKnob nan_carrier({0, 1, NAN, NAN, 1}, {true, false, false, false, false});
  nan_carrier.family.plants[3].knobs["k"] = NAN;
  EXPECT_EQ(nan_carrier.Groups().size(), 2u);
  EXPECT_EQ(nan_carrier.Groups()[0].plants + nan_carrier.Groups()[1].plants, 3u);
}

TEST(FailureAttribution, RanksByChiSquareSoThatTinyGroupsDoNotLead) {
  // Knob "a" on two plants only, one passing and one failing (spread 1); knob "b" on all 40, 18 of
  // 20 passing below its median and 2 of 20 above (spread 0.8): b leads. The chi-squares: a's
  // groups of one are 1 - 0.5 from the rate 0.5: 2 x 0.25 / 0.25 = 2; b's 8 from 10 in groups of 20
  // at a rate of 1/2: 2 x 64 / 5 = 25.6.
  PlantFamily family;
  RobustnessResult result;
  for (std::size_t i = 0; i < 40; ++i) {
    PlantKnobs knobs{{"b", static_cast<double>(i)}};
    if (i < 2) knobs["a"] = static_cast<double>(i);
    family.plants.push_back({"sample:" + std::to_string(i), "", knobs, {}});
    const bool pass = i < 2 ? i == 0 : (i < 20 ? i < 18 : i >= 38);
    result.verdicts.push_back(Verdict(i, pass, true));
  }
  const FailureAttribution a = AttributeFailures(family, result, "mpc");
  const std::vector<KnobSplit>& splits = a.by_requirement.at("overshoot");
  ASSERT_EQ(splits.size(), 2u);
  EXPECT_EQ(splits[0].knob, "b");
  EXPECT_EQ(splits[1].knob, "a");
  EXPECT_DOUBLE_EQ(splits[1].spread, 1.0);
  EXPECT_NEAR(splits[1].chi_square, 2.0, 1e-9);
}

}  // namespace
}  // namespace rigmpc
