// The friction's size (estimator/speed_estimator.hpp, "Friction size"): the part of d that aids the
// motion moves into the friction's scale without changing what the filter predicts for a command
// along the motion past the band, on the shipped config's measured characteristics (slopes not 1).
#include <gtest/gtest.h>

#include <cmath>

#include "estimator_test_util.hpp"
#include "rigmpc/model/plant_family.hpp"

namespace rigmpc {
namespace {

TEST(FrictionSizeEstimate, MovingDIntoTheSizeChangesNoPredictionAlongTheMotion) {
  // 0.9 x the emulator's friction, 5 V held open loop by its holding command (past the plant's
  // band and the model's): the filter with the size learnt and the one without see the same
  // samples and commands, and must estimate the same speed while k leaves 1.
  const EmulatorConfig ec = ApplyKnobs(test::ShippedEmulator(), {{"friction", 0.9}});
  const PlantConfig plant = test::ShippedPlant();
  RigEmulator emu(ec, plant.ts);
  emu.SetSpeed(5.0);
  const double hold = test::HoldingCommand(emu, 5.0);
  ASSERT_GT(hold, plant.motors[0].dead_zone);
  EstimatorConfig on = test::ShippedEstimatorWithFrictionModel();
  on.friction_size_std = 0.0;  // the first pushes learn the size from the innovation: a new prediction
  EstimatorConfig off = on;
  off.learn_friction_size = false;
  SpeedEstimator learnt(plant, on), fixed(plant, off);
  learnt.Reset(5.0);
  fixed.Reset(5.0);
  double worst = 0.0;
  for (int k = 0; k < 600; ++k) {
    emu.Step(RigCommand{hold, 0.0, 0.0, true});
    const double y = emu.Measure().speed;
    learnt.Update(y, true, hold, 0.0);
    fixed.Update(y, true, hold, 0.0);
    worst = std::max(worst, std::abs(learnt.speed() - fixed.speed()));
  }
  std::printf("friction size learnt %.3f, d %.3f (without: %.3f), worst speed difference %.2e V\n",
              learnt.friction_scale(), learnt.disturbance(), fixed.disturbance(), worst);
  EXPECT_LT(learnt.friction_scale(), 0.95);
  EXPECT_EQ(fixed.friction_scale(), 1.0);
  EXPECT_LT(std::abs(learnt.disturbance()), std::abs(fixed.disturbance()) - 0.1);
  EXPECT_LT(worst, 1e-9);
}

TEST(FrictionSizeEstimate, AConfigWithoutADeadZoneLearnsNoSize) {
  // A dead zone of 0 is a valid config: the size is not defined there, and nothing may divide by it.
  PlantConfig plant = ReportPlantConfig();
  plant.motors[0].dead_zone = 0.0;
  SpeedEstimator est(plant, test::ShippedEstimatorWithFrictionModel());
  est.Reset(3.0, 0.3);
  for (int k = 0; k < 200; ++k) est.Update(3.0, true, 1.0, 0.0);
  EXPECT_TRUE(std::isfinite(est.speed()));
  EXPECT_EQ(est.friction_scale(), 1.0);
}

}  // namespace
}  // namespace rigmpc
