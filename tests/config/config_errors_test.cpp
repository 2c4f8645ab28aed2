// Bad input to model/'s loaders: every kind of config error of the
// plant section of rig.yaml, of emulator.yaml and of scenario files names file, line, column and key
// path. Each test asserts the exact `file:line:col: key.path:` prefix; the positions are computed
// from the text (the first character of the offending key, value or map).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// "line:col" (1-based) of the first occurrence of `needle` in `text`, plus `offset` characters.
std::string At(const std::string& text, const std::string& needle, std::size_t offset = 0) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  EXPECT_EQ(text.find(needle, pos + 1), std::string::npos) << "ambiguous: " << needle;
  const std::size_t p = pos + offset;
  const auto line_start = text.rfind('\n', p == 0 ? 0 : p - 1);
  const std::size_t line = 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<long>(p), '\n'));
  const std::size_t col = line_start == std::string::npos ? p + 1 : p - line_start;
  return std::to_string(line) + ":" + std::to_string(col);
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

// ---------------------------------------------------------------- rig.yaml, plant section
const std::string kPlant =
    "plant:\n"
    "  ts: 0.005\n"
    "  speed_limit: 6.5\n"
    "  motors:\n"
    "    - command_limits: [-2.5, 2.5]\n"
    "      dead_zone: 1.04\n"
    "      positive: {A0: 24.88, tau: 1.915, op_command: 1.13, op_speed: 2.15}\n"
    "      negative: {A0: 24.31, tau: 1.85, op_command: -1.1, op_speed: -1.494}\n"
    "    - command_limits: [-2.5, 2.5]\n"
    "      dead_zone: 1.0\n"
    "      positive: {A0: 19.51, tau: 1.7, op_command: 1.1, op_speed: 2.4}\n"
    "      negative: {A0: 26.86, tau: 2.09, op_command: -1.1, op_speed: -2.51}\n";

std::string PlantError(const std::string& text) {
  return ErrorOf([&] { ParsePlantConfig(YamlNode::LoadString(text, "rig.yaml")["plant"]); });
}

TEST(PlantConfigErrors, TheBaseTextLoads) {
  EXPECT_EQ(PlantError(kPlant), "no error");
  const PlantConfig p = ParsePlantConfig(YamlNode::LoadString(kPlant, "rig.yaml")["plant"]);
  EXPECT_EQ(p.motors[1].negative.name, "G2-");
  EXPECT_DOUBLE_EQ(p.motors[1].negative.tau, 2.09);
}

TEST(PlantConfigErrors, UnknownKey) {
  const std::string t = Replace(kPlant, "  speed_limit: 6.5\n", "  speed_limit: 6.5\n  speed_limt: 6.5\n");
  EXPECT_THAT(PlantError(t), StartsWith("rig.yaml:" + At(t, "speed_limt") + ": plant.speed_limt: unknown key"));
  const std::string t2 = Replace(kPlant, "tau: 1.7,", "tua: 1.7,");
  EXPECT_THAT(PlantError(t2), StartsWith("rig.yaml:" + At(t2, "tua") + ": plant.motors[1].positive.tua: unknown key"));
}

TEST(PlantConfigErrors, MissingKey) {
  const std::string t = Replace(kPlant, "  ts: 0.005\n", "");
  EXPECT_EQ(PlantError(t), "rig.yaml:" + At(t, "speed_limit") + ": plant: missing key 'ts'");
  const std::string t2 = Replace(kPlant, "{A0: 26.86, tau: 2.09,", "{A0: 26.86,");
  EXPECT_EQ(PlantError(t2), "rig.yaml:" + At(t2, "{A0: 26.86") + ": plant.motors[1].negative: missing key 'tau'");
  const std::string t3 = Replace(kPlant, "      dead_zone: 1.0\n", "");
  EXPECT_EQ(PlantError(t3), "rig.yaml:" + At(t3, "command_limits: [-2.5, 2.5]\n      positive") +
                                ": plant.motors[1]: missing key 'dead_zone'");
}

TEST(PlantConfigErrors, WrongType) {
  const std::string t = Replace(kPlant, "tau: 1.7,", "tau: fast,");
  EXPECT_EQ(PlantError(t), "rig.yaml:" + At(t, "fast") + ": plant.motors[1].positive.tau: expected a number, got 'fast'");
  const std::string t2 = Replace(kPlant, "  motors:\n", "  motors: 2\n  unused:\n");
  EXPECT_THAT(PlantError(t2), StartsWith("rig.yaml:" + At(t2, "unused") + ": plant.unused: unknown key"));
  const std::string t3 = Replace(kPlant, "    - command_limits: [-2.5, 2.5]\n      dead_zone: 1.0\n",
                                 "    - command_limits: [-2.5, 2.5]\n      dead_zone: [1.0]\n");
  EXPECT_EQ(PlantError(t3), "rig.yaml:" + At(t3, "[1.0]") + ": plant.motors[1].dead_zone: expected a number");
  const std::string t4 = Replace(kPlant, "  ts: 0.005\n", "  ts: .inf\n");
  EXPECT_EQ(PlantError(t4), "rig.yaml:" + At(t4, ".inf") + ": plant.ts: must be finite, got .inf");
}

TEST(PlantConfigErrors, OutOfRange) {
  // The README's example.
  const std::string t = Replace(kPlant, "tau: 1.7,", "tau: -1.7,");
  EXPECT_EQ(PlantError(t), "rig.yaml:" + At(t, "-1.7,") + ": plant.motors[1].positive.tau: must be > 0, got -1.7");
  const std::string t2 = Replace(kPlant, "  ts: 0.005\n", "  ts: 5\n");
  EXPECT_EQ(PlantError(t2), "rig.yaml:" + At(t2, "ts: 5", 4) + ": plant.ts: must be in [0.0001, 1], got 5");
  const std::string t3 = Replace(kPlant, "op_speed: 2.4}", "op_speed: -2.4}");
  EXPECT_EQ(PlantError(t3), "rig.yaml:" + At(t3, "-2.4}") +
                                ": plant.motors[1].positive.op_speed: must be > 0 for the positive region");
  const std::string t4 = Replace(kPlant, "    - command_limits: [-2.5, 2.5]\n      dead_zone: 1.0\n",
                                 "    - command_limits: [2.5, -2.5]\n      dead_zone: 1.0\n");
  EXPECT_EQ(PlantError(t4), "rig.yaml:" + At(t4, "[2.5, -2.5]") +
                                ": plant.motors[1].command_limits: expected [min, max] with min < 0 < max");
  const std::string t5 = Replace(kPlant, "      dead_zone: 1.04\n", "      dead_zone: -1.04\n");
  EXPECT_EQ(PlantError(t5), "rig.yaml:" + At(t5, "-1.04") + ": plant.motors[0].dead_zone: must be >= 0, got -1.04");
  const std::string t6 = kPlant.substr(0, kPlant.find("    - command_limits: [-2.5, 2.5]\n      dead_zone: 1.0\n"));
  EXPECT_EQ(PlantError(t6), "rig.yaml:" + At(t6, "- command_limits") + ": plant.motors: expected 2 motors, got 1");
}

class TempFile {
 public:
  TempFile(const std::string& name, const std::string& text)
      : path_(std::string(RIGMPC_BINARY_DIR) + "/config_test_" + name) {
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

TEST(RigConfigErrors, UnknownSectionAndSyntaxErrorFromAFile) {
  const std::string t = kPlant + "controler:\n  kind: mpc\n";
  TempFile f("rig_unknown.yaml", t);
  EXPECT_THAT(ErrorOf([&] { LoadRigConfig(f.path()); }),
              StartsWith(f.path() + ":" + At(t, "controler") + ": controler: unknown key"));
  const std::string bad = "plant:\n  ts: [0.005\n";
  TempFile g("rig_syntax.yaml", bad);
  EXPECT_THAT(ErrorOf([&] { LoadRigConfig(g.path()); }), StartsWith(g.path() + ":"));
  EXPECT_THAT(ErrorOf([&] { LoadRigConfig(g.path()); }), HasSubstr("YAML syntax error"));
}

TEST(RigConfigErrors, MissingPathAndDirectory) {
  const std::string missing = std::string(RIGMPC_BINARY_DIR) + "/no_such_rig.yaml";
  EXPECT_EQ(ErrorOf([&] { LoadRigConfig(missing); }), missing + ": no such file");
  const std::string dir = RIGMPC_BINARY_DIR;
  EXPECT_EQ(ErrorOf([&] { LoadRigConfig(dir); }), dir + ": is a directory, expected a YAML file");
  EXPECT_EQ(ErrorOf([&] { LoadEmulatorConfig(missing); }), missing + ": no such file");
  EXPECT_EQ(ErrorOf([&] { LoadEmulatorConfig(dir); }), dir + ": is a directory, expected a YAML file");
  EXPECT_EQ(ErrorOf([&] { LoadScenario(missing); }), missing + ": no such file");
  EXPECT_EQ(ErrorOf([&] { LoadScenario(dir); }), dir + ": is a directory, expected a YAML file");
}

TEST(RigConfigErrors, TheRepositoryFilesLoad) {
  const std::string src = RIGMPC_SOURCE_DIR;
  EXPECT_EQ(ErrorOf([&] { LoadRigConfig(src + "/config/rig.yaml"); }), "no error");
  EXPECT_EQ(ErrorOf([&] { LoadEmulatorConfig(src + "/config/emulator.yaml"); }), "no error");
  for (const auto& entry : std::filesystem::directory_iterator(src + "/config/scenarios"))
    if (entry.path().extension() == ".yaml") {
      EXPECT_EQ(ErrorOf([&] { LoadScenario(entry.path().string()); }), "no error") << entry.path();
    }
}

// ---------------------------------------------------------------- emulator.yaml
const std::string kEmulator =
    "emulator:\n"
    "  seed: 1\n"
    "  substeps: 10\n"
    "  shaft:\n"
    "    tau_positive: 1.5\n"
    "    tau_negative: 2.0\n"
    "    breakaway_command: 1.5\n"
    "    coulomb_effort: 0.3\n"
    "    quadratic_drag: 0.02\n"
    "  saturation:\n"
    "    speed: 8.8\n"
    "    stiffness: 3.0\n"
    "    sharpness: 2.3\n"
    "  drives:\n"
    "    - {gain_positive: 17.4, gain_negative: 27.3, reference_speed_positive: 2.15, reference_speed_negative: -1.494,\n"
    "       dead_zone_positive: 0.99, dead_zone_negative: 1.03, gain_rise_positive: 0.12, gain_rise_negative: -0.01}\n"
    "    - {gain_positive: 17.2, gain_negative: 25.8, reference_speed_positive: 2.4, reference_speed_negative: -2.51,\n"
    "       dead_zone_positive: 0.94, dead_zone_negative: 0.99, gain_rise_positive: 0.05, gain_rise_negative: 0.05}\n"
    "  tachometer:\n"
    "    noise_std: 0.01\n"
    "    quantum: 0.001\n"
    "  position:\n"
    "    counts_per_volt_second: 200.0\n"
    "    noise_counts: 0.5\n"
    "  command_delay_ticks: 0\n"
    "  heartbeat_timeout: 0.3\n";

std::string EmulatorError(const std::string& text) {
  return ErrorOf([&] { ParseEmulatorConfig(YamlNode::LoadString(text, "emulator.yaml")["emulator"]); });
}

TEST(EmulatorConfigErrors, TheBaseTextLoads) {
  EXPECT_EQ(EmulatorError(kEmulator), "no error");
  const EmulatorConfig c = ParseEmulatorConfig(YamlNode::LoadString(kEmulator, "emulator.yaml")["emulator"]);
  EXPECT_DOUBLE_EQ(c.drives[1].gain_negative, 25.8);
  EXPECT_DOUBLE_EQ(c.saturation_sharpness, 2.3);
}

TEST(EmulatorConfigErrors, UnknownKey) {
  const std::string t = Replace(kEmulator, "    coulomb_effort: 0.3\n", "    coulomb_effort: 0.3\n    viscous: 1\n");
  EXPECT_THAT(EmulatorError(t), StartsWith("emulator.yaml:" + At(t, "viscous") + ": emulator.shaft.viscous: unknown key"));
  const std::string t2 = Replace(kEmulator, "gain_rise_negative: 0.05}", "gain_rise_negative: 0.05, gain: 1}");
  EXPECT_THAT(EmulatorError(t2), StartsWith("emulator.yaml:" + At(t2, "gain: 1") + ": emulator.drives[1].gain: unknown key"));
  const std::string t3 = "emulator:\n  seed: 1\nemulater: {}\n";
  TempFile f("emulator_unknown.yaml", t3);
  EXPECT_THAT(ErrorOf([&] { LoadEmulatorConfig(f.path()); }),
              StartsWith(f.path() + ":" + At(t3, "emulater") + ": emulater: unknown key"));
}

TEST(EmulatorConfigErrors, MissingKey) {
  const std::string t = Replace(kEmulator, "    sharpness: 2.3\n", "");
  EXPECT_EQ(EmulatorError(t), "emulator.yaml:" + At(t, "speed: 8.8") + ": emulator.saturation: missing key 'sharpness'");
  const std::string t2 = Replace(kEmulator, ", gain_rise_negative: 0.05}", "}");
  EXPECT_EQ(EmulatorError(t2), "emulator.yaml:" + At(t2, "{gain_positive: 17.2") +
                                   ": emulator.drives[1]: missing key 'gain_rise_negative'");
  const std::string t3 = Replace(kEmulator, "  seed: 1\n", "");
  EXPECT_EQ(EmulatorError(t3), "emulator.yaml:" + At(t3, "substeps") + ": emulator: missing key 'seed'");
}

TEST(EmulatorConfigErrors, WrongType) {
  const std::string t = Replace(kEmulator, "  seed: 1\n", "  seed: one\n");
  EXPECT_EQ(EmulatorError(t), "emulator.yaml:" + At(t, "seed: one", 6) + ": emulator.seed: expected an integer, got 'one'");
  const std::string t2 = Replace(kEmulator, "    stiffness: 3.0\n", "    stiffness: {k: 3}\n");
  EXPECT_EQ(EmulatorError(t2), "emulator.yaml:" + At(t2, "{k: 3}") + ": emulator.saturation.stiffness: expected a number");
  const std::string t3 = Replace(kEmulator, "  shaft:\n", "  shaft: 1\n  shaf:\n");
  EXPECT_THAT(EmulatorError(t3), StartsWith("emulator.yaml:" + At(t3, "shaf:") + ": emulator.shaf: unknown key"));
  // An integer key given a fraction is a wrong type, not a number silently truncated.
  const std::string t4 = Replace(kEmulator, "  command_delay_ticks: 0\n", "  command_delay_ticks: 0.5\n");
  EXPECT_EQ(EmulatorError(t4), "emulator.yaml:" + At(t4, "ticks: 0.5", 7) + ": emulator.command_delay_ticks: expected an integer, got '0.5'");
  const std::string t5 = Replace(kEmulator, "  substeps: 10\n", "  substeps: 10.5\n");
  EXPECT_EQ(EmulatorError(t5), "emulator.yaml:" + At(t5, "10.5") + ": emulator.substeps: expected an integer, got '10.5'");
}

TEST(EmulatorConfigErrors, OutOfRange) {
  const std::string t = Replace(kEmulator, "  substeps: 10\n", "  substeps: 0\n");
  EXPECT_EQ(EmulatorError(t), "emulator.yaml:" + At(t, "0\n  shaft") + ": emulator.substeps: must be in [1, 1000], got 0");
  const std::string t2 = Replace(kEmulator, "    tau_negative: 2.0\n", "    tau_negative: 0\n");
  EXPECT_EQ(EmulatorError(t2), "emulator.yaml:" + At(t2, "0\n    breakaway") + ": emulator.shaft.tau_negative: must be > 0, got 0");
  const std::string t2b = Replace(kEmulator, "    quadratic_drag: 0.02\n", "    quadratic_drag: 2\n");
  EXPECT_EQ(EmulatorError(t2b), "emulator.yaml:" + At(t2b, "drag: 2", 6) + ": emulator.shaft.quadratic_drag: must be in [0, 1], got 2");
  const std::string t3 = Replace(kEmulator, "reference_speed_negative: -2.51", "reference_speed_negative: 2.51");
  EXPECT_EQ(EmulatorError(t3), "emulator.yaml:" + At(t3, "2.51,") +
                                   ": emulator.drives[1].reference_speed_negative: must be in [-20, 0], got 2.51");
  const std::string t4 = Replace(kEmulator, "    noise_std: 0.01\n", "    noise_std: -0.01\n");
  EXPECT_EQ(EmulatorError(t4), "emulator.yaml:" + At(t4, "noise_std: -0.01", 11) + ": emulator.tachometer.noise_std: must be >= 0, got -0.01");
  const std::string t5 = Replace(kEmulator, "  seed: 1\n", "  seed: -1\n");
  EXPECT_EQ(EmulatorError(t5), "emulator.yaml:" + At(t5, "seed: -1", 6) + ": emulator.seed: must be >= 0");
  const std::string t6 = Replace(kEmulator, "  command_delay_ticks: 0\n", "  command_delay_ticks: 65\n");
  EXPECT_EQ(EmulatorError(t6), "emulator.yaml:" + At(t6, "65") + ": emulator.command_delay_ticks: must be in [0, 64], got 65");
  const std::string t7 = Replace(kEmulator, "    sharpness: 2.3\n", "    sharpness: 0.1\n");
  EXPECT_EQ(EmulatorError(t7), "emulator.yaml:" + At(t7, "sharpness: 0.1", 11) + ": emulator.saturation.sharpness: must be in [0.5, 100], got 0.1");
  const std::string one_drive = kEmulator.substr(0, kEmulator.find("    - {gain_positive: 17.2")) +
                                kEmulator.substr(kEmulator.find("  tachometer:"));
  EXPECT_EQ(EmulatorError(one_drive), "emulator.yaml:" + At(one_drive, "- {gain_positive") +
                                          ": emulator.drives: expected 2 drives, got 1");
}

// ---------------------------------------------------------------- scenario files
const std::string kScenario =
    "duration: 6.0\n"
    "description: a step, a ramp and a sine\n"
    "reference:\n"
    "  - {t: 0.0, hold: 0.0}\n"
    "  - {t: 0.5, hold: 6.0}\n"
    "  - {t: 2.0, ramp: {to: -3.0, rate: 20.0}}\n"
    "  - {t: 3.0, sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}\n"
    "brake:\n"
    "  - {t: 0.0, hold: 0.0}\n"
    "  - {t: 1.2, hold: 0.8}\n";

std::string ScenarioError(const std::string& text) {
  return ErrorOf([&] { ParseScenario(YamlNode::LoadString(text, "step.yaml"), "step"); });
}

TEST(ScenarioErrors, TheBaseTextLoads) {
  EXPECT_EQ(ScenarioError(kScenario), "no error");
  const Scenario s = ParseScenario(YamlNode::LoadString(kScenario, "step.yaml"), "step");
  EXPECT_DOUBLE_EQ(s.reference.Value(1.0), 6.0);
  EXPECT_DOUBLE_EQ(s.brake.Value(2.0), 0.8);
}

TEST(ScenarioErrors, UnknownKey) {
  const std::string t = Replace(kScenario, "duration: 6.0\n", "duration: 6.0\nlength: 6.0\n");
  EXPECT_THAT(ScenarioError(t), StartsWith("step.yaml:" + At(t, "length") + ": length: unknown key"));
  const std::string t2 = Replace(kScenario, "rate: 20.0", "rat: 20.0");
  EXPECT_THAT(ScenarioError(t2), StartsWith("step.yaml:" + At(t2, "rat:") + ": reference[2].ramp.rat: unknown key"));
  const std::string t3 = Replace(kScenario, "{t: 1.2, hold: 0.8}", "{t: 1.2, hold: 0.8, step: 1}");
  EXPECT_THAT(ScenarioError(t3), StartsWith("step.yaml:" + At(t3, "step: 1") + ": brake[1].step: unknown key"));
}

TEST(ScenarioErrors, MissingKey) {
  const std::string t = Replace(kScenario, "duration: 6.0\n", "");
  EXPECT_EQ(ScenarioError(t), "step.yaml:1:1: (top level): missing key 'duration'");
  const std::string t2 = Replace(kScenario, "{offset: 3.0, amplitude: 1.0, freq_hz: 4.0}", "{offset: 3.0, amplitude: 1.0}");
  EXPECT_EQ(ScenarioError(t2), "step.yaml:" + At(t2, "{offset") + ": reference[3].sine: missing key 'freq_hz'");
  const std::string t3 = Replace(kScenario, "{t: 0.5, hold: 6.0}", "{hold: 6.0}");
  EXPECT_EQ(ScenarioError(t3), "step.yaml:" + At(t3, "{hold: 6.0}") + ": reference[1]: missing key 't'");
  const std::string t4 = Replace(kScenario, "{t: 0.5, hold: 6.0}", "{t: 0.5}");
  EXPECT_EQ(ScenarioError(t4), "step.yaml:" + At(t4, "{t: 0.5}") + ": reference[1]: needs exactly one of hold, ramp, sine");
}

TEST(ScenarioErrors, WrongType) {
  const std::string t = Replace(kScenario, "hold: 6.0", "hold: fast");
  EXPECT_EQ(ScenarioError(t), "step.yaml:" + At(t, "fast") + ": reference[1].hold: expected a number, got 'fast'");
  const std::string t2 = Replace(kScenario, "reference:\n  - {t: 0.0, hold: 0.0}\n", "reference: {t: 0.0, hold: 0.0}\nx:\n");
  EXPECT_THAT(ScenarioError(t2), StartsWith("step.yaml:" + At(t2, "x:") + ": x: unknown key"));
  const std::string t3 = Replace(kScenario, "description: a step, a ramp and a sine\n", "description: [a, b]\n");
  EXPECT_EQ(ScenarioError(t3), "step.yaml:" + At(t3, "[a, b]") + ": description: expected a string");
  const std::string t4 = Replace(kScenario, "reference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.5, hold: 6.0}\n"
                                 "  - {t: 2.0, ramp: {to: -3.0, rate: 20.0}}\n"
                                 "  - {t: 3.0, sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}\n",
                                 "reference: 6.0\n");
  EXPECT_EQ(ScenarioError(t4), "step.yaml:" + At(t4, "6.0\nbrake") + ": reference: expected a list");
}

TEST(ScenarioErrors, OutOfRange) {
  const std::string t = Replace(kScenario, "hold: 6.0", "hold: 11.0");
  EXPECT_EQ(ScenarioError(t), "step.yaml:" + At(t, "11.0") + ": reference[1].hold: must be in [-6.5, 6.5], got 11");
  const std::string t2 = Replace(kScenario, "duration: 6.0\n", "duration: 0\n");
  EXPECT_EQ(ScenarioError(t2), "step.yaml:" + At(t2, "duration: 0", 10) + ": duration: must be in [0.01, 3600], got 0");
  const std::string t3 = Replace(kScenario, "rate: 20.0", "rate: -20.0");
  EXPECT_EQ(ScenarioError(t3), "step.yaml:" + At(t3, "-20.0") + ": reference[2].ramp.rate: must be > 0, got -20");
  const std::string t4 = Replace(kScenario, "{t: 1.2, hold: 0.8}", "{t: 1.2, hold: 5.5}");
  EXPECT_EQ(ScenarioError(t4), "step.yaml:" + At(t4, "5.5") + ": brake[1].hold: must be in [-5, 5], got 5.5");
  const std::string t5 = Replace(kScenario, "amplitude: 1.0", "amplitude: 8.0");
  EXPECT_THAT(ScenarioError(t5), StartsWith("step.yaml:" + At(t5, "{offset") +
                                            ": reference[3].sine: offset + amplitude must stay within +-6.5"));
  const std::string t6 = Replace(kScenario, "{t: 0.5, hold: 6.0}", "{t: 0.0, hold: 6.0}");
  EXPECT_EQ(ScenarioError(t6), "step.yaml:" + At(t6, "0.0, hold: 6.0", 0) +
                                   ": reference[1].t: must be later than the previous entry's t");
  const std::string t7 = Replace(kScenario, "  - {t: 0.0, hold: 0.0}\n  - {t: 0.5", "  - {t: 0.1, hold: 0.0}\n  - {t: 0.5");
  EXPECT_EQ(ScenarioError(t7), "step.yaml:" + At(t7, "0.1, hold") + ": reference[0].t: the first entry must start at t = 0");
  const std::string t8 = Replace(kScenario, "reference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.5, hold: 6.0}\n"
                                 "  - {t: 2.0, ramp: {to: -3.0, rate: 20.0}}\n"
                                 "  - {t: 3.0, sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}\n",
                                 "reference: []\n");
  EXPECT_EQ(ScenarioError(t8), "step.yaml:" + At(t8, "[]") + ": reference: needs at least one entry");
}

}  // namespace
}  // namespace rigmpc
