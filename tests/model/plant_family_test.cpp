// The plant family (model/plant_family.hpp): knobs applied to the calibrated emulator, the family
// file's sampling, and the structural options the emulator gained for it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/plant_family.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

const std::string kFamily = std::string(RIGMPC_SOURCE_DIR) + "/config/plants/family.yaml";

// The steady speed after 3 s of constant commands from rest.
double SteadySpeed(const EmulatorConfig& c, double u1, double u2) {
  RigEmulator e(c, 0.005);
  for (int k = 0; k < 600; ++k) e.Step({u1, u2, 0.0, true});
  return e.speed();
}

TEST(PlantFamily, NoKnobsIsTheBaseEmulator) {
  const EmulatorConfig base = DefaultEmulatorConfig();
  const EmulatorConfig c = ApplyKnobs(base, {});
  EXPECT_EQ(c.coulomb_effort, base.coulomb_effort);
  EXPECT_EQ(c.breakaway_command, base.breakaway_command);
  EXPECT_EQ(c.saturation_speed, base.saturation_speed);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(c.drives[i].gain_positive, base.drives[i].gain_positive);
    EXPECT_EQ(c.drives[i].dead_zone_negative, base.drives[i].dead_zone_negative);
  }
  EXPECT_EQ(SteadySpeed(c, 1.2, 0.0), SteadySpeed(base, 1.2, 0.0));
}

TEST(PlantFamily, FrictionOnTheShaftActsOnceForTwoDrives) {
  const EmulatorConfig base = DefaultEmulatorConfig();
  const EmulatorConfig shaft = ApplyKnobs(base, {{"friction_on_shaft", 1.0}});
  EXPECT_EQ(shaft.drives[0].dead_zone_positive, 0.0);
  EXPECT_EQ(shaft.drives[1].dead_zone_negative, 0.0);
  const double g = base.drives[0].gain_positive * base.drives[0].dead_zone_positive;
  EXPECT_GT(shaft.coulomb_effort, base.coulomb_effort + 0.8 * g);
  EXPECT_NEAR(shaft.breakaway_command, base.breakaway_command, 1e-12);
  // Motor 1 alone sees about the same friction either way ...
  EXPECT_NEAR(SteadySpeed(shaft, 1.15, 0.0), SteadySpeed(base, 1.15, 0.0), 0.6);
  // ... and both drives at 1.15 V lose two dead zones per drive, but one friction on the shaft.
  EXPECT_LT(SteadySpeed(base, 1.15, 1.15), 5.0);
  EXPECT_GT(SteadySpeed(shaft, 1.15, 1.15), 6.0);
  // The drives keep the headroom for that friction: one alone still saturates where the base does.
  EXPECT_NEAR(SteadySpeed(shaft, 2.5, 0.0), SteadySpeed(base, 2.5, 0.0), 0.1);
}

TEST(PlantFamily, ScalesAndDelay) {
  const EmulatorConfig base = DefaultEmulatorConfig();
  const EmulatorConfig c = ApplyKnobs(base, {{"gain_1p", 1.2},
                                             {"tau_n", 0.8},
                                             {"noise", 2.0},
                                             {"command_delay_ticks", 1},
                                             {"friction", 1.3},
                                             {"stiction", 0.5}});
  EXPECT_DOUBLE_EQ(c.drives[0].gain_positive, 1.2 * base.drives[0].gain_positive);
  EXPECT_DOUBLE_EQ(c.drives[0].gain_negative, base.drives[0].gain_negative);
  EXPECT_DOUBLE_EQ(c.tau_negative, 0.8 * base.tau_negative);
  EXPECT_DOUBLE_EQ(c.tach_noise_std, 2.0 * base.tach_noise_std);
  EXPECT_EQ(c.command_delay_ticks, 1);
  EXPECT_DOUBLE_EQ(c.drives[1].dead_zone_positive, 1.3 * base.drives[1].dead_zone_positive);
  // The breakaway keeps half its excess over motor 1's (scaled) dead zone.
  const double dz1 = 0.5 * (c.drives[0].dead_zone_positive + c.drives[0].dead_zone_negative);
  const double dz1_base = 0.5 * (base.drives[0].dead_zone_positive + base.drives[0].dead_zone_negative);
  EXPECT_NEAR(c.breakaway_command - dz1, 0.5 * (base.breakaway_command - dz1_base), 1e-12);
  EXPECT_THROW(ApplyKnobs(base, {{"gain", 1.0}}), std::invalid_argument);
  EXPECT_THROW(ApplyKnobs(base, {{"command_delay_ticks", 0.5}}), std::invalid_argument);
  EXPECT_THROW(ApplyKnobs(base, {{"command_delay_ticks", -1}}), std::invalid_argument);
  EXPECT_THROW(ApplyKnobs(base, {{"friction_on_shaft", 1.5}}), std::invalid_argument);
}

TEST(PlantFamily, TheDelayKnobAddsToTheBasesDelay) {
  EmulatorConfig late = DefaultEmulatorConfig();
  late.command_delay_ticks = 2;
  EXPECT_EQ(ApplyKnobs(late, {}).command_delay_ticks, 2);
  EXPECT_EQ(ApplyKnobs(late, {{"command_delay_ticks", 1}}).command_delay_ticks, 3);
  EXPECT_EQ(ApplyKnobs(late, {{"command_delay_ticks", 0}}).command_delay_ticks, 2);
  late.command_delay_ticks = RigEmulator::kMaxDelayTicks;
  try {
    (void)ApplyKnobs(late, {{"command_delay_ticks", 1}});
    ADD_FAILURE() << "a delay past the emulator's limit was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("command_delay_ticks"), std::string::npos) << e.what();
  }
}

TEST(PlantFamily, ViscousBrakeHoldsNothingAtRest) {
  EmulatorConfig c = DefaultEmulatorConfig();
  c.brake_law = BrakeLaw::kViscous;
  const RigEmulator viscous(c, 0.005);
  const RigEmulator coulomb(DefaultEmulatorConfig(), 0.005);
  EXPECT_EQ(viscous.BrakeEffort(0.8, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(viscous.BrakeEffort(0.8, c.brake_reference_speed), coulomb.BrakeEffort(0.8, 3.0));
  EXPECT_DOUBLE_EQ(viscous.BrakeEffort(0.8, 2 * c.brake_reference_speed), 2 * coulomb.BrakeEffort(0.8, 6.0));
  // A shaft at rest under a 1 V viscous brake breaks away as without one.
  RigEmulator e(c, 0.005);
  for (int k = 0; k < 40; ++k) e.Step({1.6, 0.0, 1.0, true});
  EXPECT_GT(e.speed(), 0.5);
}

TEST(PlantFamily, TheShippedFileIsSeededAndInRange) {
  const PlantFamily a = LoadPlantFamily(kFamily);
  const PlantFamily b = LoadPlantFamily(kFamily);
  ASSERT_EQ(a.plants.size(), 56u);  // 6 corners, 50 samples
  EXPECT_EQ(a.plants[0].name, "corner:calibrated");
  EXPECT_EQ(a.plants[6].name, "sample:0");
  int delayed = 0, shaft = 0;
  for (std::size_t i = 0; i < a.plants.size(); ++i) {
    EXPECT_EQ(a.plants[i].knobs, b.plants[i].knobs);
    if (i < 6) continue;
    const PlantKnobs& k = a.plants[i].knobs;
    for (const char* g : {"gain_1p", "gain_1n", "gain_2p", "gain_2n", "tau_p", "tau_n"}) {
      EXPECT_GE(k.at(g), 0.8);
      EXPECT_LE(k.at(g), 1.2);
    }
    EXPECT_GE(k.at("noise"), 0.5);
    EXPECT_LE(k.at("noise"), 2.0);
    delayed += k.at("command_delay_ticks") == 1 ? 1 : 0;
    shaft += k.at("friction_on_shaft") == 1.0 ? 1 : 0;
  }
  // Both the structures and the delays are drawn (binomial: 50 draws, p = 1/2 and 1/3).
  EXPECT_GT(delayed, 10);
  EXPECT_LT(delayed, 40);
  EXPECT_GT(shaft, 5);
  // Sample k does not depend on how many are drawn.
  const PlantFamily few = LoadPlantFamily(kFamily, 3);
  ASSERT_EQ(few.plants.size(), 9u);
  EXPECT_EQ(few.plants[8].knobs, a.plants[8].knobs);
}

TEST(PlantFamily, AnotherSeedIsAnotherDrawOfTheSameRangesWithTheSameCorners) {
  const PlantFamily shipped = LoadPlantFamily(kFamily, 4);
  const PlantFamily other = LoadPlantFamily(kFamily, 4, 7);
  const PlantFamily again = LoadPlantFamily(kFamily, 4, shipped.seed);
  EXPECT_EQ(shipped.seed, 2026);
  EXPECT_EQ(other.seed, 7);
  ASSERT_EQ(other.plants.size(), shipped.plants.size());
  for (std::size_t i = 0; i < shipped.plants.size(); ++i) {
    EXPECT_EQ(again.plants[i].knobs, shipped.plants[i].knobs);
    if (i < 6) EXPECT_EQ(other.plants[i].knobs, shipped.plants[i].knobs) << other.plants[i].name;
    else EXPECT_NE(other.plants[i].knobs.at("gain_1p"), shipped.plants[i].knobs.at("gain_1p")) << i;
  }
  // `rigmpc run --family-plant sample:K --family-seed N` replays the same plant.
  EXPECT_EQ(FamilyPlantEmulator(kFamily, "sample:3", 7).drives[0].gain_positive,
            other.plants[9].emulator.drives[0].gain_positive);
  EXPECT_NE(FamilyPlantEmulator(kFamily, "sample:3", 7).drives[0].gain_positive,
            FamilyPlantEmulator(kFamily, "sample:3").drives[0].gain_positive);
}

TEST(PlantFamily, BadFilesNameTheKey) {
  const std::string dir = std::string(RIGMPC_BINARY_DIR) + "/plant_family_test";
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& text) {
    const std::string path = dir + "/family.yaml";
    FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
    return path;
  };
  const std::string base = "family: {base: " + std::string(RIGMPC_SOURCE_DIR) + "/config/emulator.yaml, seed: 1, ";
  try {
    LoadPlantFamily(write(base + "samples: 2, sample: {gains: [0.8, 1.2]}}\n"));
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("family.sample.gains"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("unknown knob"), std::string::npos) << e.what();
  }
  try {
    LoadPlantFamily(write(base + "samples: 2, sample: {noise: [2.0, 1.0]}}\n"));
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("lo <= hi"), std::string::npos) << e.what();
  }
  try {
    LoadPlantFamily(write(base + "samples: 0, corners: [{name: x, set: {friction_on_shaft: 2}}]}\n"));
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("family.corners[0].set"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigmpc
