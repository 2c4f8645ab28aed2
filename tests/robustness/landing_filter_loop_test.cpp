// The landing filter in closed loop (mpc.landing_time_constant): with two ticks of command delay
// that the config states, the MPC predicts its landings through the two commands in flight, and a
// plant whose push the model misses lands past the bound by the part of those moves it misses.
// On the family's first samples and corners, the filter at 14 ms keeps the bound on more plants
// than the plain landing does, and meets R1, no limit cycle, R3 and R4 on as many plants.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "family_plant_run.hpp"

namespace rigmpc {
namespace {

struct Counts {
  std::map<std::string, int> pass;  // requirement -> plants that meet it
  int plants = 0;
};

Counts RunWithTwoStatedTicks(double time_constant) {
  RobustnessOptions o = testing::MpcOnly({"mpc.landing_time_constant=" + std::to_string(time_constant)});
  o.stated_delay_ticks = 2;
  const testing::FamilyFileRun run = testing::RunFamilyFile("family.yaml", 20, -1, o);
  Counts c;
  for (const RobustnessVerdict& v : run.result.verdicts) {
    EXPECT_TRUE(v.stop.empty()) << run.family.plants[v.plant].name << ": " << v.stop;
    ++c.plants;
    for (const auto& [requirement, ok] : v.pass) c.pass[requirement] += ok ? 1 : 0;
  }
  return c;
}

TEST(LandingFilterLoop, WithTwoStatedTicksMorePlantsKeepTheBound) {
  const Counts plain = RunWithTwoStatedTicks(0.0), filtered = RunWithTwoStatedTicks(0.014);
  ASSERT_EQ(plain.plants, 26);
  ASSERT_EQ(filtered.plants, plain.plants);
  EXPECT_GE(filtered.pass.at("overshoot"), plain.pass.at("overshoot") + 3)
      << "bound kept on " << filtered.pass.at("overshoot") << " with the filter, " << plain.pass.at("overshoot") << " without";
  for (const char* requirement : {"R1", "no_limit_cycle", "R3", "R4"})
    EXPECT_GE(filtered.pass.at(requirement), plain.pass.at(requirement)) << requirement;
}

}  // namespace
}  // namespace rigmpc
