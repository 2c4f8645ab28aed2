// A plant with less friction than the config: a d that aids the motion is read as a friction that
// much smaller (estimator/speed_estimator.hpp, "Friction size"). Read as a push instead, it puts the
// jump of the dead band's inverse where the plant has none: the loop hunts across the plant's dead
// band edge at every held speed, and at rest pushes against a friction that is not there.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "family_plant_run.hpp"
#include "rigmpc/control/metrics.hpp"

namespace rigmpc {
namespace {

// The steady RMS(y - r) over the tachometer noise, the limit-cycle measure of `rigmpc robustness`.
double RmsOverNoise(const testing::FamilyPlantRun& r, const std::string& scenario) {
  const Scenario sc = LoadScenario(std::string(RIGMPC_SOURCE_DIR) + "/config/scenarios/" + scenario);
  MetricsOptions mo;
  mo.ts = 0.005;
  return ComputeMetrics(r.run.records, sc, mo).rms_error_steady / (0.01 * r.knobs.at("noise"));
}

TEST(FrictionSize, LessFrictionThanTheConfigIsLearntAndTheLoopHoldsWithoutHunting) {
  // sample:30: 0.74 x the config's friction, all of it per drive, no delay, noise x0.61. With the
  // friction read as the config's, the 3 V holds of the 4 Hz scenarios were 1.6-1.85 x the noise
  // off the reference: the loop hunted across the plant's dead band edge.
  for (const char* scenario : {"sine_4hz_pos3.yaml", "sine_4hz_neg3.yaml"}) {
    const auto on = testing::RunFamilyPlant("sample:30", scenario);
    const auto off = testing::RunFamilyPlant("sample:30", scenario, 0, {"estimator.learn_friction_size=false"});
    ASSERT_TRUE(on && off);
    EXPECT_NEAR(on->knobs.at("friction"), 0.742, 0.001);
    EXPECT_EQ(on->knobs.at("friction_on_shaft"), 0.0);
    EXPECT_EQ(on->run.loop.reason, StopReason::kScenarioEnd);
    std::printf("sample:30 %s: rms/noise %.2f learnt (friction %.2f), %.2f as the config's\n", scenario,
                RmsOverNoise(*on, scenario), on->run.friction_scale, RmsOverNoise(*off, scenario));
    EXPECT_NEAR(on->run.friction_scale, 0.742, 0.06) << scenario;
    EXPECT_LT(RmsOverNoise(*on, scenario), 1.3) << scenario;
    EXPECT_GT(RmsOverNoise(*off, scenario), 1.5) << scenario;
  }
}

TEST(FrictionSize, AtRestNoPushAgainstAFrictionThatIsNotThere) {
  // steps_small ends -2.5 -> 0 V at 7.5 s. The friction's error is no push: taken as one (a d that
  // aided the backward motion, held at rest), the MPC pushed against it and the shaft crept at
  // 0.013 V.
  const auto r = testing::RunFamilyPlant("sample:30", "steps_small.yaml");
  ASSERT_TRUE(r);
  double creep = 0.0;
  int n = 0;
  for (const TickRecord& rec : r->run.records)
    if (rec.t >= 8.0 && rec.t < 8.9) {
      creep += std::abs(rec.y_true);
      ++n;
    }
  ASSERT_GT(n, 0);
  EXPECT_LT(creep / n, 0.003);
}

// The MPC, recording the least friction size it was given over the run.
class SizeWatch final : public Controller {
 public:
  explicit SizeWatch(MpcController& mpc) : mpc_(mpc) {}
  std::string_view name() const noexcept override { return mpc_.name(); }
  int preview_length() const noexcept override { return mpc_.preview_length(); }
  bool uses_friction_model() const noexcept override { return mpc_.uses_friction_model(); }
  void Reset(double y0) noexcept override { mpc_.Reset(y0); }
  ControlOutput Compute(const ControlInput& in) noexcept override {
    if (std::isfinite(in.friction_scale)) least = std::min(least, in.friction_scale);
    return mpc_.Compute(in);
  }
  double least{1.0};

 private:
  MpcController& mpc_;
};

TEST(FrictionSize, AnAccelerationsGainErrorIsNoFrictionSize) {
  // strong_fast: drives 1.2 x, 0.8 x the friction. On the 4 Hz sine around 3 V the shaft never
  // holds a speed: d aids every acceleration by the gain's error in proportion to the push, and
  // taken as friction the size ran down to 0.36 within the run.
  const std::string source = RIGMPC_SOURCE_DIR;
  const PlantFamily family = LoadPlantFamily(source + "/config/plants/family.yaml");
  const RigConfigFile rig = LoadRigConfig(source + "/config/rig.yaml");
  for (const FamilyPlant& p : family.plants) {
    if (p.name != "corner:strong_fast") continue;
    const SimulationSetup setup = LoadSimulationSetup(rig, p.emulator);
    MpcController mpc(setup.plant, ParseMpcConfig(rig.root["mpc"]));
    SizeWatch watch(mpc);
    const SimulationRun run = Simulate(watch, setup, LoadScenario(source + "/config/scenarios/sine_4hz_pos3.yaml"));
    EXPECT_EQ(run.loop.reason, StopReason::kScenarioEnd);
    std::printf("strong_fast sine_4hz_pos3: least friction size %.2f, at the end %.2f\n", watch.least,
                run.friction_scale);
    EXPECT_GT(watch.least, 0.7);
    return;
  }
  ADD_FAILURE() << "no corner:strong_fast";
}

TEST(FrictionSize, TheConfigsFrictionStaysTheConfigs) {
  // The calibrated emulator has the config's friction: its size is read as the config's within a
  // few per cent, whatever the noise of d.
  for (const char* scenario : {"steps_small.yaml", "brake_steps.yaml", "sine_4hz_zero.yaml"}) {
    const auto r = testing::RunFamilyPlant("corner:calibrated", scenario);
    ASSERT_TRUE(r);
    EXPECT_GT(r->run.friction_scale, 0.97) << scenario;
  }
}

}  // namespace
}  // namespace rigmpc
