// The estimator's uncertain-input regime, its jump-based spike test and its command delay line
// (estimator/speed_estimator.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "estimator_test_util.hpp"
#include "rigmpc/model/plant_family.hpp"

namespace rigmpc {
namespace {

// Converged at 3 V with motor 1 holding it.
struct Holding {
  PlantConfig plant = test::ShippedPlant();
  EmulatorConfig emulator = test::ShippedEmulator();
  double u1{};
  SpeedEstimator Make(const EstimatorConfig& c) {
    RigEmulator emu(emulator, plant.ts);
    u1 = test::HoldingCommand(emu, 3.0);
    SpeedEstimator est(plant, c);
    est.Reset(3.0);
    for (int k = 0; k < 2000; ++k) est.Update(3.0, true, u1, 0.0);
    return est;
  }
};

TEST(EstimatorRegime, ADriftFarFromThePredictionIsUsedNotRejected) {
  // The shaft slows by 0.1 V a tick (a brake of about 1.5 V the estimate does not know yet): every
  // sample is more than the gate from the prediction after a few ticks, but none jumps.
  Holding h;
  for (const bool jump_test : {true, false}) {
    EstimatorConfig c = test::ShippedEstimator();
    c.reacquire_after = 0;
    c.change_threshold = 0.0;  // the gate alone: the step detector would take the drift as a step
    SpeedEstimator est = h.Make(c);
    double worst = 0.0;
    for (int k = 1; k <= 15; ++k) {
      const double y = 3.0 - 0.1 * k;
      // Without the jump test (the gate alone) this is what a sample far off the prediction got.
      const bool far = std::abs(y - est.speed()) > 0.32;
      if (!jump_test && far) est.Update(NAN, false, h.u1, 0.0);
      else est.Update(y, true, h.u1, 0.0);
      worst = std::max(worst, std::abs(est.speed() - y));
    }
    if (jump_test) {
      EXPECT_EQ(est.rejected(), 0);
      EXPECT_LT(worst, 0.45);
      EXPECT_LT(est.disturbance(), -0.5);  // the drift is learned as a disturbance
    } else {
      EXPECT_GT(worst, 0.7);  // the gate alone loses the shaft
    }
  }
}

TEST(EstimatorRegime, ASpikeAfterADriftIsStillRejected) {
  Holding h;
  EstimatorConfig c = test::ShippedEstimator();
  SpeedEstimator est = h.Make(c);
  for (int k = 1; k <= 10; ++k) est.Update(3.0 - 0.05 * k, true, h.u1, 0.0);
  EXPECT_EQ(est.Update(2.5 + 2.0, true, h.u1, 0.0), EstimatorEvent::kRejected);
  EXPECT_EQ(est.Update(2.45, true, h.u1, 0.0), EstimatorEvent::kUpdated);
}

// Both drives at full command from rest for 0.3 s on a plant whose friction acts once on the shaft
// (the model takes two dead zones off two drives): d's change over the start.
double DisturbanceAfterSaturatedStart(double input_uncertainty_std) {
  const PlantFamily family = LoadPlantFamily(RIGMPC_SOURCE_DIR "/config/plants/family.yaml", 0);
  const EmulatorConfig* shaft = nullptr;
  for (const FamilyPlant& p : family.plants)
    if (p.name == "corner:shaft_friction_strong") shaft = &p.emulator;
  EXPECT_NE(shaft, nullptr);
  const PlantConfig plant = test::ShippedPlant();
  EstimatorConfig c = test::ShippedEstimator();
  c.friction_model = true;
  c.input_uncertainty_std = input_uncertainty_std;
  SpeedEstimator est(plant, c);
  RigEmulator emu(*shaft, plant.ts);
  est.Reset(0.0);
  for (int k = 0; k < 60; ++k) {
    emu.Step({2.5, 2.5, 0.0, true});
    est.Update(emu.Measure().speed, true, 2.5, 2.5);
    EXPECT_EQ(est.input_uncertain(), true);
  }
  return est.disturbance();
}

TEST(EstimatorRegime, TheDisturbanceDoesNotWindUpWhileBothDrivesSaturate) {
  const double with = DisturbanceAfterSaturatedStart(0.5);
  const double without = DisturbanceAfterSaturatedStart(0.0);
  std::printf("d after a saturated start: %.3f with the uncertain-input gain, %.3f without\n", with, without);
  // d grows at the uncertain gain and returns towards zero at the certain one (so that a released
  // brake is unlearned at once): about a fifth of the wind-up without the regime.
  EXPECT_LT(std::abs(with), 0.5);
  EXPECT_GT(std::abs(without), 4 * std::abs(with));
}

TEST(EstimatorRegime, TheUncertainGainFollowsTheTachometerMoreAndDLess) {
  EstimatorConfig c = test::ShippedEstimator();
  const SpeedEstimator est(test::ShippedPlant(), c);
  for (Region r : {Region::kPositive, Region::kNegative}) {
    EXPECT_GT(est.uncertain_gain(r)(0), 2 * est.gain(r)(0));
    EXPECT_LT(est.uncertain_gain(r)(1), est.gain(r)(1));
  }
}

TEST(EstimatorRegime, AStatedDelayPredictsWithTheCommandApplied) {
  // Emulator with 2 ticks of command delay, a command step at 3 V: the estimate that knows the delay
  // stays closer to the true speed.
  PlantConfig delayed = test::ShippedPlant();
  delayed.command_delay_ticks = 2;
  EmulatorConfig ec = test::ShippedEmulator();
  ec.command_delay_ticks = 2;
  ec.tach_noise_std = 0.0;
  EstimatorConfig c = test::ShippedEstimator();
  c.friction_model = true;
  double err[2] = {0, 0};
  int i = 0;
  for (const PlantConfig& plant : {delayed, test::ShippedPlant()}) {
    RigEmulator emu(ec, plant.ts);
    emu.SetSpeed(3.0);
    const double hold = test::HoldingCommand(emu, 3.0);
    SpeedEstimator est(plant, c);
    est.Reset(3.0);
    for (int k = 0; k < 400; ++k) {
      const double u1 = k < 300 ? hold : hold + 0.2;
      emu.Step({u1, 0.0, 0.0, true});
      est.Update(emu.Measure().speed, true, u1, 0.0);
      if (k >= 300) err[i] = std::max(err[i], std::abs(est.speed() - emu.speed()));
    }
    ++i;
  }
  std::printf("worst |w^ - w| after a command step through 2 ticks of delay: %.4f V stated, %.4f V not\n", err[0],
              err[1]);
  EXPECT_LT(err[0], 0.5 * err[1]);
}

TEST(EstimatorRegime, ACommandStepIsAnUncertainTick) {
  // A tick of transport delay that the config does not state would still apply the last command:
  // a step of more than twice input_uncertainty_std makes that tick uncertain, a small change not.
  Holding h;
  EstimatorConfig c = test::ShippedEstimator();
  c.command_delay_std = 0.0;  // the shaft here never answers: that would be learnt as delay
  SpeedEstimator est = h.Make(c);
  est.Update(3.0, true, h.u1, 0.0);
  EXPECT_FALSE(est.input_uncertain());
  est.Update(3.0, true, h.u1 - 0.5, 0.0);
  EXPECT_FALSE(est.input_uncertain());
  // Up: down would brake the shaft, uncertain while it does (EstimatorRegime.ADriveBrakingAChangingSpeedIsUncertain).
  const double stepped = h.u1 - 0.5 + 2.0 * c.input_uncertainty_std + 0.1;
  est.Update(3.0, true, stepped, 0.0);
  EXPECT_TRUE(est.input_uncertain());
  est.Update(3.0, true, stepped, 0.0);
  EXPECT_FALSE(est.input_uncertain());
}

TEST(EstimatorRegime, ADriveBrakingAChangingSpeedIsUncertain) {
  // A drive against the rotation works on the other side of its dead band than the push whose
  // error d carries: uncertain on every tick it brakes a changing speed, not only on the step into
  // it, and for either drive; not where the speed holds, where a braking tick is the friction
  // inverse changing sides on the noise.
  Holding h;
  EstimatorConfig c = test::ShippedEstimator();
  c.command_delay_std = 0.0;
  SpeedEstimator est = h.Make(c);
  for (int k = 0; k < 5; ++k) {
    est.Update(3.0, true, -0.3, 0.0);  // the first is the step into it
    EXPECT_TRUE(est.input_uncertain()) << k;
  }
  // The shaft holds 3 V on the braking command (a disturbance drives it): d learns that, and the
  // prediction holds too.
  for (int k = 0; k < 4000; ++k) est.Update(3.0, true, -0.3, 0.0);
  EXPECT_FALSE(est.input_uncertain());
  // Motor 2 past its dead band against the rotation, motor 1 inside its own (so not both pushing).
  for (int k = 0; k < 4000; ++k) est.Update(3.0, true, h.u1, 0.0);
  EXPECT_FALSE(est.input_uncertain());
  est.Update(3.0, true, 0.0, -1.5);  // the step
  EXPECT_TRUE(est.input_uncertain());
  est.Update(3.0, true, 0.0, -1.5);
  EXPECT_TRUE(est.input_uncertain());
}

TEST(EstimatorRegime, AnUncertainTickKeepsTheUncertainSpeedGainWhileDReturns) {
  // d at about -0.5 (the shaft holds 3 V on more command than the model needs), then a command step
  // (an uncertain tick) whose sample lies above the prediction: d steps towards zero at the certain
  // gain, the speed at the uncertain one (the input's effect on it is what is uncertain).
  Holding h;
  EstimatorConfig c = test::ShippedEstimator();
  c.command_delay_std = 0.0;
  c.change_threshold = 0.0;
  SpeedEstimator est = h.Make(c);
  for (int k = 0; k < 2000; ++k) est.Update(3.0, true, h.u1 + 0.5, 0.0);
  ASSERT_LT(est.disturbance(), -0.4);
  const double u1 = h.u1 + 0.5 - 2.0 * c.input_uncertainty_std - 0.2;
  SpeedEstimator predicted = est;
  predicted.Update(NAN, false, u1, 0.0);
  const double y = predicted.speed() + 0.05;
  est.Update(y, true, u1, 0.0);
  ASSERT_TRUE(est.input_uncertain());
  const double nu = y - predicted.speed();
  EXPECT_NEAR((est.speed() - predicted.speed()) / nu, est.uncertain_gain(Region::kPositive)(0), 1e-6);
  EXPECT_NEAR((est.disturbance() - predicted.disturbance()) / nu, est.gain(Region::kPositive)(1), 1e-6);
}

TEST(EstimatorRegime, TheDisturbanceHoldsWhileStictionHoldsTheShaft) {
  // At rest a push past the model's dead zone that does not move the shaft (stiction) teaches d
  // nothing: d is not observable there. It would wind up to the push otherwise (to about -0.26 V).
  // The speed estimate leans towards the model's motion by what the speed gain leaves of it.
  EstimatorConfig c = test::ShippedEstimatorWithFrictionModel();
  SpeedEstimator est(test::ShippedPlant(), c);
  est.Reset(0.0);
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    est.Update(0.0, true, 1.3, 0.0);
    worst = std::max(worst, std::abs(est.speed()));
  }
  std::printf("a 1.3 V push for 1 s on a shaft held by stiction: d %.4f, |w^| up to %.3f V\n", est.disturbance(),
              worst);
  EXPECT_LT(std::abs(est.disturbance()), 0.02);
  EXPECT_LT(worst, 0.1);
}

TEST(EstimatorRegime, AShaftHeldByStictionTeachesNoDelay) {
  // Command changes that a held shaft does not answer look like a long delay; at rest none is learnt.
  SpeedEstimator est(test::ShippedPlant(), test::ShippedEstimatorWithFrictionModel());
  est.Reset(0.0);
  for (int k = 0; k < 400; ++k) est.Update(0.0, true, (k / 10) % 2 == 0 ? 1.1 : 1.4, 0.0);
  std::printf("commands a held shaft does not follow: delay %.3f ticks (std %.3f)\n", est.command_delay(),
              est.unstated_delay_std());
  EXPECT_LT(est.command_delay(), 0.05);
}

TEST(EstimatorRegime, ACommandStepIsCertainOnceTheDelayIsLearnt) {
  // The tick after a command step is uncertain because the delay might apply the old command; once
  // command changes have taught the delay, a 1.2 V step is not (it still is with no delay learnt).
  const PlantConfig plant = test::ShippedPlant();
  for (const bool learn : {true, false}) {
    EstimatorConfig c = test::ShippedEstimatorWithFrictionModel();
    if (!learn) c.command_delay_std = 0.0;
    RigEmulator emu(test::ShippedEmulator(), plant.ts);
    emu.SetSpeed(3.0);
    const double hold = test::HoldingCommand(emu, 3.0);
    SpeedEstimator est(plant, c);
    est.Reset(3.0);
    auto tick = [&](double u1) {
      emu.Step({u1, 0.0, 0.0, true});
      est.Update(emu.Measure().speed, true, u1, 0.0);
    };
    for (int k = 0; k < 400; ++k) tick(hold + ((k / 20) % 2 == 0 ? 0.3 : -0.3));
    tick(hold);
    if (learn) {
      EXPECT_LT(est.unstated_delay_std(), 0.2);
    }
    tick(hold + 1.2);
    EXPECT_EQ(est.input_uncertain(), !learn) << (learn ? "learnt" : "not learnt");
  }
}

TEST(EstimatorRegime, AGainErrorAtACommandChangeIsNoStepOfD) {
  // Drives 25 % stronger than the model: a 50 ms command pulse at 2 V (a loop's move) leaves
  // innovations that a step of d at its onset would also leave. The step detector does not take
  // it; a brake step later in the same run, onto a steady command, it takes. (The closed-loop
  // case, the loop's answer to a brake taken as a second step: step_detector_loop_test.cpp.)
  EmulatorConfig strong = test::ShippedEmulator();
  for (DriveParams& d : strong.drives) {
    d.gain_positive *= 1.25;
    d.gain_negative *= 1.25;
  }
  const PlantConfig plant = test::ShippedPlant();
  RigEmulator emu(strong, plant.ts);
  emu.SetSpeed(2.0);
  const double hold = test::HoldingCommand(emu, 2.0);
  SpeedEstimator est(plant, test::ShippedEstimatorWithFrictionModel());
  est.Reset(2.0);
  for (int k = 0; k < 600; ++k) {
    const double u1 = k >= 400 && k < 400 + 10 ? hold + 0.6 : hold;
    emu.Step({u1, 0.0, 0.0, true});
    est.Update(emu.Measure().speed, true, u1, 0.0);
  }
  EXPECT_EQ(est.changes(), 0);
  for (int k = 0; k < 200; ++k) {
    emu.Step({hold, 0.0, 0.5, true});
    est.Update(emu.Measure().speed, true, hold, 0.0);
  }
  EXPECT_EQ(est.changes(), 1);
}

}  // namespace
}  // namespace rigmpc
