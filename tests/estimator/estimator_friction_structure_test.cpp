// The estimator learns where the friction acts (estimator/speed_estimator.hpp, "Friction
// structure"): per drive, on the shaft, or half each, from braking pulses on the emulator with that
// structure; and it leaves the shaft fraction alone while nothing brakes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "estimator_test_util.hpp"
#include "rigmpc/model/plant_family.hpp"

namespace rigmpc {
namespace {

// Motor 1 at u1(k) for 140 ticks, `runs` times over, from rest; the shaft fraction learnt.
double LearntShaftFraction(const EmulatorConfig& ec, int runs, const std::function<double(int)>& u1) {
  const PlantConfig plant = test::ShippedPlant();
  RigEmulator emu(ec, plant.ts);
  SpeedEstimator est(plant, test::ShippedEstimatorWithFrictionModel());
  est.Reset(0.0);
  RigCommand cmd{0.0, 0.0, 0.0, true};
  for (int run = 0; run < runs; ++run) {
    for (int k = 0; k < 140; ++k) {
      cmd.u1 = u1(k);
      emu.Step(cmd);
      est.Update(emu.Measure().speed, true, cmd.u1, 0.0);
    }
  }
  return est.shaft_fraction();
}

// Three times: motor 1 spins the shaft up from rest to about 2.5 V in 0.3 s, then brakes at -1.5 V
// for 0.1 s (or keeps pushing), then lets go.
double LearntShaftFraction(const EmulatorConfig& ec, bool brake) {
  return LearntShaftFraction(ec, 3, [brake](int k) { return k < 60 ? 1.6 : (k < 80 ? (brake ? -1.5 : 1.6) : 0.0); });
}

TEST(FrictionStructure, PerDriveStaysPerDrive) {
  const double f = LearntShaftFraction(test::ShippedEmulator(), true);
  std::printf("learnt shaft fraction of the calibrated (per-drive) emulator: %.3f\n", f);
  EXPECT_LT(f, 0.15);
}

TEST(FrictionStructure, OnTheShaftIsLearntFromTheBrakingPulses) {
  const EmulatorConfig shaft = ApplyKnobs(test::ShippedEmulator(), {{"friction_on_shaft", 1.0}});
  // Not all the way to 1: the linear model's speed lags the true shaft in the fast stop, and the
  // last ticks above the rotation band read part of that lag as a drive's dead band.
  const double f = LearntShaftFraction(shaft, true);
  std::printf("learnt shaft fraction of a shaft-friction plant: %.3f\n", f);
  EXPECT_GT(f, 0.6);
}

TEST(FrictionStructure, HalfAndHalfLandsInBetween) {
  const EmulatorConfig half = ApplyKnobs(test::ShippedEmulator(), {{"friction_on_shaft", 0.5}});
  const double f = LearntShaftFraction(half, true);
  std::printf("learnt shaft fraction of a half-and-half plant: %.3f\n", f);
  EXPECT_GT(f, 0.2);
  EXPECT_LT(f, 0.6);
}

TEST(FrictionStructure, WithoutBrakingNothingIsLearnt) {
  // Motor 1 alone pushing along the motion: both structures predict the same, f keeps its prior.
  const EmulatorConfig shaft = ApplyKnobs(test::ShippedEmulator(), {{"friction_on_shaft", 1.0}});
  EXPECT_EQ(LearntShaftFraction(shaft, false), 0.0);
}

// Once: the spin-up as above, then a landing's braking of 4 ticks that changes by 2.3 V every tick
// (-2.5 and -0.2 in turn), as a near time-optimal approach does: each braking tick follows a
// command step whose effect the delay, not learnt yet, makes uncertain.
double LearntShaftFractionFromALanding(const EmulatorConfig& ec) {
  return LearntShaftFraction(ec, 1, [](int k) { return k < 60 ? 1.6 : (k < 64 ? (k % 2 ? -0.2 : -2.5) : 0.0); });
}

TEST(FrictionStructure, ABrakingThatChangesEveryTickTeachesItToo) {
  // Such a tick counts (with the delay's uncertainty in its innovation variance; what that term is
  // worth shows on the family, docs/plant_family.md item 14): skipped, this landing taught nothing
  // (0.000 on the shaft).
  const EmulatorConfig shaft = ApplyKnobs(test::ShippedEmulator(), {{"friction_on_shaft", 1.0}});
  const double on_shaft = LearntShaftFractionFromALanding(shaft);
  const double per_drive = LearntShaftFractionFromALanding(test::ShippedEmulator());
  // A tick of delay the config does not state: each braking command acts a tick late, which reads
  // as a structure; the delay's uncertainty in the variance keeps f near the prior.
  const EmulatorConfig late = ApplyKnobs(test::ShippedEmulator(), {{"command_delay_ticks", 1.0}});
  const double per_drive_late = LearntShaftFractionFromALanding(late);
  std::printf("learnt shaft fraction from a braking that changes every tick: %.3f on the shaft, %.3f per drive, "
              "%.3f per drive a tick late\n", on_shaft, per_drive, per_drive_late);
  EXPECT_GT(on_shaft, 0.5);
  EXPECT_LT(per_drive, 0.15);
  EXPECT_LT(per_drive_late, 0.15);
}

TEST(FrictionStructure, AZeroStdFixesItAtTheConfigsStructure) {
  const PlantConfig plant = test::ShippedPlant();
  EstimatorConfig c = test::ShippedEstimatorWithFrictionModel();
  c.friction_structure_std = 0.0;
  const EmulatorConfig shaft = ApplyKnobs(test::ShippedEmulator(), {{"friction_on_shaft", 1.0}});
  RigEmulator emu(shaft, plant.ts);
  SpeedEstimator est(plant, c);
  est.Reset(0.0);
  for (int k = 0; k < 400; ++k) {
    const RigCommand cmd{k < 200 ? 1.25 : -1.5, 0.0, 0.0, true};
    emu.Step(cmd);
    est.Update(emu.Measure().speed, true, cmd.u1, 0.0);
  }
  EXPECT_EQ(est.shaft_fraction(), 0.0);
  PlantConfig on_shaft = plant;
  on_shaft.friction_on_shaft = true;
  EXPECT_EQ(SpeedEstimator(on_shaft, c).shaft_fraction(), 1.0);
}

}  // namespace
}  // namespace rigmpc
