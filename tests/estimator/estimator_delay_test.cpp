// The estimator learns the command delay that the config does not state
// (estimator/speed_estimator.hpp, "Command delay"): from command steps on an emulator that applies
// its commands 0, 1 or 2 ticks late, on top of a stated delay, and not from a brake step that the
// commands answer.
#include <gtest/gtest.h>

#include <cstdio>

#include "estimator_test_util.hpp"

namespace rigmpc {
namespace {

// Motor 1 holds 3 V for 1 s (d settles), then adds 0.3 V for 10 ticks every 40 ticks, `pulses`
// times (five: the shaft climbs to about 4 V).
double LearntDelay(int plant_delay, int stated_delay, int pulses = 5) {
  PlantConfig plant = test::ShippedPlant();
  plant.command_delay_ticks = stated_delay;
  EmulatorConfig ec = test::ShippedEmulator();
  ec.command_delay_ticks = plant_delay;
  RigEmulator emu(ec, plant.ts);
  emu.SetSpeed(3.0);
  const double lo = test::HoldingCommand(emu, 3.0), hi = lo + 0.3;
  SpeedEstimator est(plant, test::ShippedEstimatorWithFrictionModel());
  est.Reset(3.0);
  RigCommand cmd{lo, 0.0, 0.0, true};
  for (int k = 0; k < 200 + 40 * pulses; ++k) {
    cmd.u1 = k >= 200 && k % 40 < 10 ? hi : lo;
    emu.Step(cmd);
    est.Update(emu.Measure().speed, true, cmd.u1, 0.0);
  }
  std::printf("plant %d ticks late, %d stated: learnt %.3f ticks (std %.3f)\n", plant_delay, stated_delay,
              est.command_delay(), est.unstated_delay_std());
  return est.command_delay();
}

TEST(CommandDelay, NoneIsLearntWhereThereIsNone) { EXPECT_NEAR(LearntDelay(0, 0), 0.0, 0.2); }

TEST(CommandDelay, OneTickNotStatedIsLearnt) { EXPECT_NEAR(LearntDelay(1, 0), 1.0, 0.2); }

// Slower: past the first tick only the first tick after each step teaches (the next one's
// innovation is not quiet).
TEST(CommandDelay, TwoTicksNotStatedAreLearnt) {
  EXPECT_GT(LearntDelay(2, 0, 5), 1.5);
  EXPECT_NEAR(LearntDelay(2, 0, 15), 2.0, 0.2);
}

TEST(CommandDelay, TheUnstatedTickComesOnTopOfTheStatedOnes) { EXPECT_NEAR(LearntDelay(3, 2), 3.0, 0.2); }

// The config can overstate the delay too: its error is learnt both ways, down to none. As upwards,
// five pulses leave it short of a whole tick's error (0.68 for one tick too many) and fifteen reach it.
TEST(CommandDelay, AnOverstatedDelayIsLearntDown) {
  EXPECT_NEAR(LearntDelay(0, 2), 0.0, 0.2);
  EXPECT_NEAR(LearntDelay(1, 2, 15), 1.0, 0.2);
  EXPECT_NEAR(LearntDelay(2, 2, 15), 2.0, 0.2);  // and a right statement stays
}

TEST(CommandDelay, FixedWhenItsStdIsZero) {
  PlantConfig plant = test::ShippedPlant();
  EstimatorConfig c = test::ShippedEstimator();
  c.command_delay_std = 0.0;
  SpeedEstimator est(plant, c);
  est.Reset(3.0);
  for (int k = 0; k < 50; ++k) est.Update(3.0, true, k % 2 == 0 ? 1.0 : 1.5, 0.0);  // the shaft never answers
  EXPECT_EQ(est.command_delay(), 0.0);
}

// A brake step with the commands answering it one tick later (a proportional loop on the
// innovation's sign): the innovation and the command change move together, which is not delay.
TEST(CommandDelay, ABrakeThatTheCommandsAnswerIsNotDelay) {
  const PlantConfig plant = test::ShippedPlant();
  RigEmulator emu(test::ShippedEmulator(), plant.ts);
  emu.SetSpeed(3.0);
  const double hold = test::HoldingCommand(emu, 3.0);
  SpeedEstimator est(plant, test::ShippedEstimatorWithFrictionModel());
  est.Reset(3.0);
  RigCommand cmd{hold, 0.0, 0.0, true};
  for (int k = 0; k < 400; ++k) {
    cmd.brake = (k / 100) % 2 == 1 ? 0.6 : 0.0;
    emu.Step(cmd);
    est.Update(emu.Measure().speed, true, cmd.u1, 0.0);
    cmd.u1 = std::clamp(hold - est.disturbance() + 5.0 * (3.0 - est.speed()), -2.5, 2.5);
  }
  std::printf("brake steps answered by the commands: learnt %.3f ticks\n", est.command_delay());
  EXPECT_LT(est.command_delay(), 0.3);
}

}  // namespace
}  // namespace rigmpc
