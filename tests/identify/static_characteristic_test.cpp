// The friction model's input map comes from the rig, not from the emulator's parameters: the static
// characteristic that config/rig.yaml ships (plant.motors[i].static_characteristic) is what the
// static experiment (`rigmpc identify --experiment static --write`) selects on the default emulator,
// and with it the linear model's steady state is the measured speed along the sweep.
#include <gtest/gtest.h>

#include <cmath>

#include "identify_helpers.hpp"
#include "rigmpc/model/friction.hpp"
#include "rigmpc/model/identify_characteristic.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::test {
namespace {

StaticCharacteristic Sweep(int motor) {
  StaticExperiment e;
  e.motor = motor;
  return RunStaticOnEmulator(RepoEmulatorConfig(), e);
}

TEST(StaticCharacteristicIdentification, TheShippedMapIsWhatTheSweepSelectsOnTheDefaultEmulator) {
  const PlantConfig shipped = LoadRigConfig(SourcePath("config/rig.yaml")).plant;
  for (int motor = 1; motor <= 2; ++motor) {
    const StaticCharacteristic sc = Sweep(motor);
    const MotorConfig& m = shipped.motors[static_cast<std::size_t>(motor - 1)];
    for (int direction : {+1, -1}) {
      SCOPED_TRACE("motor " + std::to_string(motor) + (direction > 0 ? " +" : " -"));
      const std::vector<CharacteristicPoint> got = SelectCharacteristic(sc, direction);
      const std::vector<CharacteristicPoint>& want = direction > 0 ? m.characteristic_positive : m.characteristic_negative;
      ASSERT_EQ(got.size(), want.size());
      for (std::size_t k = 0; k < got.size(); ++k) {
        EXPECT_NEAR(got[k].command, want[k].command, 1e-9);
        EXPECT_NEAR(got[k].speed, want[k].speed, 0.01);  // the tachometer's noise, averaged over 1 s
        EXPECT_LE(std::abs(got[k].speed), 0.85 * 6.56);   // unsaturated
      }
      // At least the span of the report's operating points: 1.1 - 1.25 V of command.
      ASSERT_GE(got.size(), 4u);
      EXPECT_LE(std::abs(got.front().command), 1.1 + 1e-9);
      EXPECT_GE(std::abs(got.back().command), 1.2 - 1e-9);
    }
  }
}

TEST(StaticCharacteristicIdentification, TheMapsSteadyStateIsTheMeasuredSpeed) {
  // Along the sweep, A0 * Effective(u) is the speed the shaft holds (to the tachometer's noise);
  // the dead zone alone is off by up to 0.3 V of speed on motor 1 (the command map's knee).
  const PlantConfig shipped = LoadRigConfig(SourcePath("config/rig.yaml")).plant;
  const FrictionModel with_map(shipped, 0.05);
  PlantConfig plain = shipped;
  for (MotorConfig& m : plain.motors) m.characteristic_positive.clear(), m.characteristic_negative.clear();
  const FrictionModel dead_zone(plain, 0.05);
  const StaticCharacteristic sc = Sweep(1);
  double worst_map = 0, worst_dead_zone = 0;
  for (const StaticPoint& p : sc.points) {
    const double y = p.speed_from_motion;
    if (std::abs(y) < 0.2 || std::abs(y) > 0.85 * 6.56) continue;
    const double A0 = y > 0 ? shipped.motors[0].positive.A0 : shipped.motors[0].negative.A0;
    worst_map = std::max(worst_map, std::abs(A0 * with_map.Effective(0, p.command) - y));
    worst_dead_zone = std::max(worst_dead_zone, std::abs(A0 * dead_zone.Effective(0, p.command) - y));
  }
  EXPECT_LT(worst_map, 0.02);
  EXPECT_GT(worst_dead_zone, 0.2);
  RecordProperty("worst_map_V", std::to_string(worst_map));
  RecordProperty("worst_dead_zone_V", std::to_string(worst_dead_zone));
}

}  // namespace
}  // namespace rigmpc::test
