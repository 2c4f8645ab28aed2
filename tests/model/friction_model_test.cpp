// model/friction.hpp and model/static_input_map.hpp: without a static characteristic the friction
// model is the dead zone, bit for bit as before; with one it is the Hammerstein inverse of the
// measured characteristic (speed / A0), Effective the inverse of Compensate away from the smoothing
// band, continuous through zero, and the MPC's effective command range follows the map.
#include <gtest/gtest.h>

#include <cmath>

#include "rigmpc/model/friction.hpp"
#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {
namespace {

PlantConfig WithCharacteristic() {
  PlantConfig p = ReportPlantConfig();
  p.motors[0].characteristic_positive = {{1.10, 1.187}, {1.15, 2.782}, {1.20, 4.217}, {1.25, 5.263}};
  p.motors[0].characteristic_negative = {{-1.05, -0.226}, {-1.10, -1.492}, {-1.15, -2.732}};
  return p;
}

TEST(FrictionModel, WithoutACharacteristicItIsTheDeadZoneBitForBit) {
  const PlantConfig p = ReportPlantConfig();
  const FrictionModel f(p, 0.05);
  for (int i = 0; i < 2; ++i) {
    const double dz = p.motors[static_cast<std::size_t>(i)].dead_zone;
    EXPECT_EQ(f.dead_zone(i), dz);
    for (double u = -2.5; u <= 2.5; u += 0.0137) {
      const double expected = u > dz ? u - dz : (u < -dz ? u + dz : 0.0);
      EXPECT_EQ(f.Effective(i, u), expected) << u;
      EXPECT_EQ(f.Compensate(i, u), u + dz * std::tanh(u / 0.05)) << u;
      for (Region r : {Region::kPositive, Region::kNegative}) {
        EXPECT_EQ(f.Effective(i, u, r), expected) << u;
        EXPECT_EQ(f.Compensate(i, u, r), u + dz * std::tanh(u / 0.05)) << u;
      }
    }
    const auto [lo, hi] = EffectiveCommandRange(p.motors[static_cast<std::size_t>(i)], true);
    EXPECT_EQ(lo, p.motors[static_cast<std::size_t>(i)].command_min + dz);
    EXPECT_EQ(hi, p.motors[static_cast<std::size_t>(i)].command_max - dz);
    const auto [lo0, hi0] = EffectiveCommandRange(p.motors[static_cast<std::size_t>(i)], false);
    EXPECT_EQ(lo0, -2.5);
    EXPECT_EQ(hi0, 2.5);
  }
}

TEST(FrictionModel, TheMapPassesThroughTheMeasuredSpeedsOverA0) {
  const PlantConfig p = WithCharacteristic();
  const FrictionModel f(p, 0.05);
  for (const CharacteristicPoint& c : p.motors[0].characteristic_positive)
    EXPECT_NEAR(f.Effective(0, c.command), c.speed / 24.88, 1e-12) << c.command;
  for (const CharacteristicPoint& c : p.motors[0].characteristic_negative)
    EXPECT_NEAR(f.Effective(0, c.command), c.speed / 24.31, 1e-12) << c.command;
  // The dead zone of each direction: where the first two points reach zero speed.
  EXPECT_NEAR(f.dead_zone(0, +1), 1.10 - 1.187 * 0.05 / (2.782 - 1.187), 1e-12);
  EXPECT_NEAR(f.dead_zone(0, -1), 1.05 - 0.226 * 0.05 / (1.492 - 0.226), 1e-12);
  EXPECT_EQ(f.Effective(0, 1.06), 0.0);
  EXPECT_GT(f.Effective(0, 1.07), 0.0);
  // Beyond the last point the last segment's slope goes on (the speed saturates there, the drive
  // does not): at 2.5 V the effective command is 5.263 / 24.88 + 1.25 * (5.263 - 4.217) / 0.05 / 24.88.
  const double slope = (5.263 - 4.217) / 0.05 / 24.88;
  EXPECT_NEAR(f.Effective(0, 2.5), 5.263 / 24.88 + 1.25 * slope, 1e-12);
  const auto [lo, hi] = EffectiveCommandRange(p.motors[0], true);
  EXPECT_NEAR(hi, f.Effective(0, 2.5), 1e-15);
  EXPECT_NEAR(lo, f.Effective(0, -2.5), 1e-15);
  // Motor 2 has none: its dead zone.
  EXPECT_EQ(f.Effective(1, 1.5), 1.5 - 1.0);
}

TEST(FrictionModel, EffectiveInvertsCompensateAwayFromTheSmoothingBand) {
  const PlantConfig p = WithCharacteristic();
  const double s = 0.05;
  const FrictionModel f(p, s);
  for (double v = -1.4; v <= 1.4; v += 0.001) {
    const StaticInputMap m = MakeStaticInputMap(p.motors[0], v < 0 ? -1 : +1);
    // The unsmoothed inverse U(b) = b + BlendedOffset(b), all of the friction in the drive, is exact.
    const double b = std::abs(v);
    EXPECT_NEAR(m.Effective(b + m.BlendedOffset(b, 1.0, 0.0, 1.0)), b, 1e-12) << v;
    // The smoothed one differs by Offset (1 - tanh(|v| / s)): < 1e-3 V beyond 4 smoothing widths.
    if (b >= 4 * s) {
      EXPECT_NEAR(f.Effective(0, f.Compensate(0, v)), v, 1e-3) << v;
    }
  }
}

TEST(FrictionModel, ABrakingCommandHasItsSignsDeadZoneAndTheRotationsGain) {
  // Motor 1 with both maps: past their last points the positive one rises 0.841 per volt, the
  // negative one 1.020 (speed / A0 per volt of command). A negative command on a shaft turning
  // forward (region positive) acts with the forward slope: the negative map times 0.841 / 1.020.
  PlantConfig p = WithCharacteristic();
  const FrictionModel f(p, 0.05);
  const double slope_pos = (5.263 - 4.217) / 0.05 / 24.88;
  const double slope_neg = (2.732 - 1.492) / 0.05 / 24.31;
  for (const double u : {-1.1, -1.5, -2.5}) {
    EXPECT_EQ(f.Effective(0, u, Region::kNegative), f.Effective(0, u));
    EXPECT_NEAR(f.Effective(0, u, Region::kPositive), f.Effective(0, u) * slope_pos / slope_neg, 1e-12);
  }
  for (const double u : {1.1, 1.5, 2.5}) {
    EXPECT_EQ(f.Effective(0, u, Region::kPositive), f.Effective(0, u));
    EXPECT_NEAR(f.Effective(0, u, Region::kNegative), f.Effective(0, u) * slope_neg / slope_pos, 1e-12);
  }
  // The inverse in each region (the smoothing acts on the rescaled command).
  for (Region r : {Region::kPositive, Region::kNegative}) {
    for (double v = -1.2; v <= 1.2; v += 0.01) {
      if (std::abs(v) >= 0.25) {  // 4 widths of the rescaled v
        EXPECT_NEAR(f.Effective(0, f.Compensate(0, v, r), r), v, 1e-3) << v;
      }
    }
  }
}

TEST(FrictionModel, CompensateIsContinuousThroughZeroAndMonotone) {
  const FrictionModel f(WithCharacteristic(), 0.05);
  double prev = f.Compensate(0, -0.5);
  for (double v = -0.5 + 1e-4; v <= 0.5; v += 1e-4) {
    const double u = f.Compensate(0, v);
    EXPECT_GT(u, prev) << v;
    EXPECT_LT(u - prev, 1e-4 * (1.0 + 1.1 / 0.05)) << v;  // no jump: the slope stays below 1 + D / s
    prev = u;
  }
  EXPECT_EQ(f.Compensate(0, 0.0), 0.0);
}

// The friction's structure (model/friction.hpp): a shaft fraction f blends the drives' maps with
// the identity and puts f dz_1 of Coulomb friction against the motion.
TEST(FrictionModel, OnTheShaftTheDrivesAreLinearAndTheFrictionOpposesTheMotion) {
  PlantConfig p = ReportPlantConfig();
  p.friction_on_shaft = true;
  const FrictionModel f(p, 0.05);
  EXPECT_EQ(f.shaft_fraction(), 1.0);
  for (int i = 0; i < 2; ++i)
    for (double u = -2.5; u <= 2.5; u += 0.0137) {
      EXPECT_DOUBLE_EQ(f.Effective(i, u, Region::kPositive), u);
      EXPECT_DOUBLE_EQ(f.Compensate(i, u, Region::kNegative), u);
    }
  const double dz = p.motors[0].dead_zone;
  EXPECT_NEAR(f.MotionFriction(1.0), dz, 1e-12);
  EXPECT_NEAR(f.MotionFriction(-1.0), -dz, 1e-12);
  EXPECT_EQ(f.MotionFriction(0.0), 0.0);
  const auto [lo, hi] = f.EffectiveRange(0, -2.5, 2.5);
  EXPECT_DOUBLE_EQ(lo, -2.5);
  EXPECT_DOUBLE_EQ(hi, 2.5);
}

TEST(FrictionModel, AShaftFractionInBetweenIsInvertedAndBrakesBetweenTheTwo) {
  const PlantConfig p = ReportPlantConfig();
  FrictionModel f(p, 0.05);
  const double dz = p.motors[0].dead_zone;
  for (double frac : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    f.set_shaft_fraction(frac);
    // Past the band where the blended map still has the dead band's slope f (|v| < f dz) and the
    // smoothing, the inverse is exact whatever the fraction.
    for (double v = -1.4; v <= 1.4; v += 0.01) {
      if (std::abs(v) < frac * dz + 0.5) continue;
      EXPECT_NEAR(f.Effective(0, f.Compensate(0, v)), v, 1e-6) << frac << " " << v;
    }
    // A braking command of -1.5 V on a shaft turning forward: -(1.5 - dz) per drive, and with f
    // on the shaft the friction's f dz more.
    const double braking = f.Effective(0, -1.5, Region::kPositive) - f.MotionFriction(1.0);
    EXPECT_NEAR(braking, -(1.5 - dz) - 2.0 * frac * dz, 1e-9) << frac;
    EXPECT_NEAR(f.EffectivePerShaftFraction(0, -1.5, Region::kPositive) - f.MotionFrictionPerShaftFraction(1.0),
                -2.0 * dz, 1e-9);
  }
  f.set_shaft_fraction(1.7);
  EXPECT_EQ(f.shaft_fraction(), 1.0);
  f.set_shaft_fraction(-0.2);
  EXPECT_EQ(f.shaft_fraction(), 0.0);
}

TEST(FrictionModel, TheBlendIsInvertedExactlyAwayFromTheSmoothingBand) {
  // Whatever the shaft fraction, on a dead zone and on a measured characteristic (whose slopes are
  // not 1), in both regions, and inside the dead band where the blend's slope is f (u = v / f).
  // Inverted with the drive map's offset, a blend at f = 0.5 on the characteristic was 0.04 V off.
  for (const PlantConfig& p : {ReportPlantConfig(), WithCharacteristic()}) {
    FrictionModel f(p, 0.05);
    for (double frac : {0.25, 0.5, 0.75}) {
      f.set_shaft_fraction(frac);
      for (Region r : {Region::kPositive, Region::kNegative})
        for (double v = -2.0; v <= 2.0; v += 0.01) {
          if (std::abs(v) < 0.2) continue;  // 4 widths of the smoothing
          EXPECT_NEAR(f.Effective(0, f.Compensate(0, v, r), r), v, 1e-3) << frac << " " << v;
        }
    }
  }
}

TEST(FrictionModel, AScaledFrictionIsTheDeadZoneOfThatSizeAndIsInvertedExactly) {
  // k = 0.7 (1.3): every dead band 0.7 (1.3) times the config's, the shaft friction too; the
  // inverse delivers v away from the smoothing band at every shaft fraction, in both regions.
  const PlantConfig p = ReportPlantConfig();
  FrictionModel f(p, 0.05);
  for (double k : {0.7, 1.3}) {
    f.set_friction_scale(k);
    for (int i = 0; i < 2; ++i) {
      const double dz = k * p.motors[static_cast<std::size_t>(i)].dead_zone;
      for (double u = -2.5; u <= 2.5; u += 0.0137) {
        const double expected = u > dz ? u - dz : (u < -dz ? u + dz : 0.0);
        EXPECT_NEAR(f.DriveEffective(i, u), expected, 1e-12) << k << " " << u;
      }
    }
  }
  for (const PlantConfig& plant : {ReportPlantConfig(), WithCharacteristic()})
    for (double k : {0.7, FrictionModel::kMinFrictionScale, 1.3, FrictionModel::kMaxFrictionScale}) {
      FrictionModel g(plant, 0.05);
      g.set_friction_scale(k);
      for (double frac : {0.0, 0.5, 1.0}) {
        g.set_shaft_fraction(frac);
        EXPECT_NEAR(g.MotionFriction(1.0), frac * k * plant.motors[0].dead_zone * std::tanh(20.0), 1e-12);
        for (int i = 0; i < 2; ++i)
          for (Region r : {Region::kPositive, Region::kNegative})
            for (double v = -2.0; v <= 2.0; v += 0.01) {
              if (std::abs(v) < 0.3) continue;  // 6 widths of the smoothing: at f = 0 a braking push's is wider
              EXPECT_NEAR(g.Effective(i, g.Compensate(i, v, r), r), v, 1e-3) << k << " " << frac << " " << i << " " << v;
            }
      }
    }
  // Bounded: no negative friction, none past the largest scale, nothing from a NaN.
  f.set_friction_scale(-1.0);
  EXPECT_EQ(f.friction_scale(), FrictionModel::kMinFrictionScale);
  f.set_friction_scale(2.0);
  EXPECT_EQ(f.friction_scale(), FrictionModel::kMaxFrictionScale);
  f.set_friction_scale(std::nan(""));
  EXPECT_EQ(f.friction_scale(), FrictionModel::kMaxFrictionScale);
}

}  // namespace
}  // namespace rigmpc
