// Open-loop scenarios (the key `open_loop`: u1, u2 as piecewise hold / ramp / sine), played through
// the tick loop by OpenLoopController with the supervisor armed; and the rig config that
// `identify --write` makes of an identified plant section.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "plant_yaml.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/open_loop.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/model/identify_experiment.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {
namespace {

using ::testing::HasSubstr;

const std::string kSource = RIGMPC_SOURCE_DIR;

Scenario Parse(const std::string& text) { return ParseScenario(YamlNode::LoadString(text, "exp.yaml"), "exp"); }

std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(OpenLoopScenario, ReadsU1AndU2LikeAReference) {
  const Scenario s = Parse(R"(duration: 4.0
open_loop:
  u1:
    - {t: 0.0, hold: 2.0}
    - {t: 1.0, ramp: {to: 1.2, rate: 2.0}}
    - {t: 2.0, sine: {offset: 1.2, amplitude: 0.1, freq_hz: 1.0}}
  u2:
    - {t: 0.0, hold: 0.0}
    - {t: 3.0, hold: -1.5}
brake:
  - {t: 0.0, hold: 0.0}
)");
  EXPECT_TRUE(s.open_loop);
  EXPECT_DOUBLE_EQ(s.u1.Value(0.5), 2.0);
  EXPECT_DOUBLE_EQ(s.u1.Value(1.25), 1.5);
  EXPECT_NEAR(s.u1.Value(2.25), 1.3, 1e-12);
  EXPECT_DOUBLE_EQ(s.u2.Value(3.5), -1.5);
  EXPECT_DOUBLE_EQ(s.reference.Value(1.0), 0.0);  // no reference: 0
  EXPECT_FALSE(Parse("duration: 1.0\nreference:\n  - {t: 0.0, hold: 1.0}\n").open_loop);
}

TEST(OpenLoopScenario, ErrorsNameTheField) {
  EXPECT_THAT(ErrorOf("duration: 1.0\nopen_loop:\n  u3:\n    - {t: 0.0, hold: 1.0}\n"),
              HasSubstr("exp.yaml:3:3: open_loop.u3: unknown key"));
  EXPECT_THAT(ErrorOf("duration: 1.0\nopen_loop:\n  u1:\n    - {t: 0.5, hold: 1.0}\n"),
              HasSubstr("open_loop.u1[0].t: the first entry must start at t = 0"));
  EXPECT_THAT(ErrorOf("duration: 1.0\nopen_loop:\n  u2:\n    - {t: 0.0, hold: 11.0}\n"),
              HasSubstr("open_loop.u2[0].hold: must be in [-2.5, 2.5]"));
  EXPECT_THAT(ErrorOf("duration: 1.0\n"), HasSubstr("missing key 'reference'"));
}

TEST(OpenLoopScenario, TheShippedExperimentIsTheReportsG1PlusStep) {
  const Scenario file = LoadScenario(kSource + "/config/scenarios/experiments/step_G1p.yaml");
  const Scenario built = StepExperimentScenario(ReportStepExperiments()[0]);
  ASSERT_TRUE(file.open_loop);
  EXPECT_DOUBLE_EQ(file.duration, built.duration);
  for (double t = 0; t < built.duration; t += 0.1) {
    EXPECT_DOUBLE_EQ(file.u1.Value(t), built.u1.Value(t)) << t;
    EXPECT_DOUBLE_EQ(file.u2.Value(t), 0.0) << t;
  }
}

// The commands reach the plant as the profile says, and the supervisor's other checks stay armed.
TEST(OpenLoopRun, PlaysTheProfileAndStopsSafelyOnOverspeed) {
  const SimulationSetup s = LoadSimulationSetup(kSource + "/config/rig.yaml", kSource + "/config/emulator.yaml");
  const Scenario sc = Parse(R"(duration: 6.0
open_loop:
  u1:
    - {t: 0.0, hold: 2.5}
  u2:
    - {t: 0.0, hold: 2.5}
)");
  OpenLoopSetup setup{s.plant, s.estimator, s.supervisor};
  setup.supervisor.overspeed = 5.0;
  RigEmulator emu(s.emulator, s.plant.ts);
  EmulatorPlant plant(emu);
  VectorSink sink(2000);
  LoopOptions lo;
  const LoopResult r = RunOpenLoop(plant, sc, setup, lo, sink);
  EXPECT_EQ(r.reason, StopReason::kOverspeed) << r.message;
  ASSERT_GT(sink.records().size(), 10u);
  EXPECT_DOUBLE_EQ(sink.records()[5].u1, 2.5);
  EXPECT_DOUBLE_EQ(sink.records()[5].u2, 2.5);
  EXPECT_EQ(sink.records().back().u1, 0.0);  // ramped down
  EXPECT_LT(emu.speed(), 6.0);  // 5 V, then the 50 V/s ramp to zero (0.05 s)
}

TEST(OpenLoopRun, ARunWithoutAReferenceIsNotATrackingError) {
  const SimulationSetup s = LoadSimulationSetup(kSource + "/config/rig.yaml", kSource + "/config/emulator.yaml");
  const Scenario sc = StepExperimentScenario(ReportStepExperiments()[2]);  // 29 s at speeds far from r = 0
  OpenLoopSetup setup{s.plant, s.estimator, s.supervisor};
  RigEmulator emu(s.emulator, s.plant.ts);
  EmulatorPlant plant(emu);
  IdentLogSink sink(static_cast<std::size_t>(sc.Ticks(s.plant.ts)));
  LoopOptions lo;
  const LoopResult r = RunOpenLoop(plant, sc, setup, lo, sink);
  EXPECT_EQ(r.reason, StopReason::kScenarioEnd) << r.message;
  EXPECT_EQ(sink.log().size(), static_cast<std::size_t>(sc.Ticks(s.plant.ts)));
  EXPECT_EQ(sink.dropped(), 0);
  const Scenario closed_loop = Parse("duration: 1.0\nreference:\n  - {t: 0.0, hold: 1.0}\n");
  EXPECT_THROW(OpenLoopController{closed_loop}, std::invalid_argument);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The written config is the base config with only its plant section replaced.
TEST(IdentifiedConfig, OnlyThePlantSectionChangesAndItLoads) {
  const std::string base = ReadFile(kSource + "/config/rig.yaml");
  const PlantConfig configured = LoadRigConfig(kSource + "/config/rig.yaml").plant;
  app::Identified found;
  IdentifiedStep g1;
  g1.motor = 1;
  g1.model = {"G1+", 31.0, 1.7, 1.13, 1.27};
  g1.fit.r2 = 0.9999;
  found.steps.push_back(g1);
  const std::string plant = app::PlantYaml(found, configured, "rigmpc identify --plant test");
  const std::string written = app::ReplacePlantSection(base, plant);
  EXPECT_EQ(written.substr(written.find("\nestimator:")), base.substr(base.find("\nestimator:")));
  EXPECT_EQ(written.substr(0, written.find("plant:")), base.substr(0, base.find("plant:")));
  const std::string path = ::testing::TempDir() + "/identified_rig.yaml";
  std::ofstream(path) << written;
  const PlantConfig got = LoadRigConfig(path).plant;
  EXPECT_DOUBLE_EQ(got.motors[0].positive.A0, 31.0);
  EXPECT_NEAR(got.motors[0].dead_zone, 1.13 - 1.27 / 31.0, 1e-4);  // G1+ alone: its implied dead zone
  EXPECT_DOUBLE_EQ(got.motors[0].negative.A0, configured.motors[0].negative.A0);
  // G1+'s characteristic was measured on another plant: left out; G1-'s stays.
  EXPECT_TRUE(got.motors[0].characteristic_positive.empty());
  EXPECT_EQ(got.motors[0].characteristic_negative.size(), configured.motors[0].characteristic_negative.size());
  EXPECT_EQ(got.motors[1].characteristic_positive.size(), configured.motors[1].characteristic_positive.size());
  // What the plant section says besides the motors is kept.
  PlantConfig delayed = configured;
  delayed.command_delay_ticks = 2;
  delayed.friction_on_shaft = true;
  std::ofstream(path) << app::ReplacePlantSection(base, app::PlantYaml(found, delayed, "rigmpc identify"));
  EXPECT_EQ(LoadRigConfig(path).plant.command_delay_ticks, 2);
  EXPECT_TRUE(LoadRigConfig(path).plant.friction_on_shaft);
  // Writing again over the written file replaces the section again, once.
  const std::string twice = app::ReplacePlantSection(written, plant);
  EXPECT_EQ(twice, written);
}

}  // namespace
}  // namespace rigmpc
