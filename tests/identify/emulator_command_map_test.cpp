// The emulator's command map (docs/identify.md: a gain that rises, A0 about 25 near OP1+ and about
// 30 near 1.2 V of command): each drive's Hammerstein input nonlinearity, (1 + boost) times steeper
// just past the dead band and nominal above the knee; its config keys (optional, validated, errors
// that name file:line:col and the key path); and that it leaves the pole alone.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "identify_helpers.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc::test {
namespace {

using ::testing::StartsWith;

// The static effort of drive i per volt of command between u and u + du at speed w.
double Slope(const RigEmulator& emu, int i, double u, double w, double du = 1e-4) {
  return (emu.DriveEffort(i, u + du, w) - emu.DriveEffort(i, u, w)) / du;
}

TEST(EmulatorCommandMap, BoostZeroIsAPlainDeadBand) {
  EmulatorConfig c = RepoEmulatorConfig();
  for (auto& d : c.drives) d.boost_positive = d.boost_negative = 0.0;
  const RigEmulator emu(c, 0.005);
  const DriveParams& d = c.drives[0];
  for (const double u : {1.06, 1.1, 1.2, 1.5, 2.0}) {
    SCOPED_TRACE(u);
    EXPECT_NEAR(emu.DriveEffort(0, u, 2.15), d.gain_positive * (u - d.dead_zone_positive), 1e-9);
    EXPECT_NEAR(emu.DriveEffort(0, -u, -1.494), -d.gain_negative * (u - d.dead_zone_negative), 1e-9);
  }
  EXPECT_EQ(emu.DriveEffort(0, 0.5 * d.dead_zone_positive, 1.0), 0.0);
}

TEST(EmulatorCommandMap, SteeperPastTheDeadBandNominalAboveTheKnee) {
  const EmulatorConfig c = RepoEmulatorConfig();
  const RigEmulator emu(c, 0.005);
  const DriveParams& d = c.drives[0];
  ASSERT_GT(d.boost_positive, 0.0);
  const double w = d.reference_speed_positive;  // where the speed factor is 1
  const double below = d.dead_zone_positive + 0.3 * d.boost_knee;
  const double above = d.dead_zone_positive + 3.0 * d.boost_knee;
  EXPECT_NEAR(Slope(emu, 0, below, w), d.gain_positive * (1.0 + d.boost_positive), 0.03 * d.gain_positive);
  EXPECT_NEAR(Slope(emu, 0, above, w), d.gain_positive, 0.03 * d.gain_positive);
  // Far above the knee the drive carries a constant extra of boost * knee volts of command.
  const double u = 2.5;
  EXPECT_NEAR(emu.DriveEffort(0, u, w) / d.gain_positive,
              u - d.dead_zone_positive + d.boost_positive * d.boost_knee, 1e-3);
  // The map is monotone and continuous across the knee (no step larger than the steepest slope).
  double prev = 0.0;
  for (double v = d.dead_zone_positive; v <= 2.5; v += 0.001) {
    const double e = emu.DriveEffort(0, v, w);
    EXPECT_GE(e, prev) << v;
    EXPECT_LT(e - prev, 0.001 * d.gain_positive * (1.0 + d.boost_positive) + 1e-9) << v;
    prev = e;
  }
}

TEST(EmulatorCommandMap, TheValidationSharesG1plusPole) {
  // Section 1.4: "the transfer function needs to be modified by a multiplicative factor but the
  // position of the pole does not change". The command map changes the gain, not the pole.
  const EmulatorConfig cfg = RepoEmulatorConfig();
  const IdentifiedStep g1 = RunOnEmulator(cfg, ReportStepExperiments()[0]);
  const IdentifiedStep v = RunOnEmulator(cfg, ReportValidationExperiment());
  EXPECT_NEAR(v.model.tau, g1.model.tau, 0.06 * g1.model.tau);
  EXPECT_GT(v.model.A0, 1.1 * g1.model.A0);  // and the gain is larger there
}

// ---------------------------------------------------------------- config keys
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

std::string At(const std::string& text, const std::string& needle, std::size_t offset = 0) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  EXPECT_EQ(text.find(needle, pos + 1), std::string::npos) << "ambiguous: " << needle;
  const std::size_t p = pos + offset;
  const auto line_start = text.rfind('\n', p == 0 ? 0 : p - 1);
  const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(p), '\n');
  const std::size_t col = line_start == std::string::npos ? p + 1 : p - line_start;
  return std::to_string(line) + ":" + std::to_string(col);
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

const std::string kEmulator =
    "emulator:\n"
    "  seed: 1\n"
    "  substeps: 10\n"
    "  shaft: {tau_positive: 1.8, tau_negative: 1.9, breakaway_command: 1.5, coulomb_effort: 0.3, quadratic_drag: 0}\n"
    "  saturation: {speed: 6.8, stiffness: 33, sharpness: 20}\n"
    "  drives:\n"
    "    - {gain_positive: 18.5, gain_negative: 25.0, reference_speed_positive: 2.15, reference_speed_negative: -1.494,\n"
    "       dead_zone_positive: 1.05, dead_zone_negative: 1.03, gain_rise_positive: 0.01, gain_rise_negative: 0,\n"
    "       boost_positive: 0.64, boost_negative: 0.02, boost_knee: 0.14, boost_sharpness: 11.4}\n"
    "    - {gain_positive: 21.1, gain_negative: 24.8, reference_speed_positive: 2.4, reference_speed_negative: -2.51,\n"
    "       dead_zone_positive: 0.97, dead_zone_negative: 0.99, gain_rise_positive: 0, gain_rise_negative: 0.02}\n"
    "  tachometer: {noise_std: 0.01, quantum: 0.001}\n"
    "  position: {counts_per_volt_second: 200, noise_counts: 0.5}\n"
    "  command_delay_ticks: 0\n"
    "  heartbeat_timeout: 0.3\n";

std::string EmulatorError(const std::string& text) {
  return ErrorOf([&] { ParseEmulatorConfig(YamlNode::LoadString(text, "emulator.yaml")["emulator"]); });
}

TEST(EmulatorCommandMapConfig, KeysLoadAndAreOptional) {
  ASSERT_EQ(EmulatorError(kEmulator), "no error");
  const EmulatorConfig c = ParseEmulatorConfig(YamlNode::LoadString(kEmulator, "emulator.yaml")["emulator"]);
  EXPECT_DOUBLE_EQ(c.drives[0].boost_positive, 0.64);
  EXPECT_DOUBLE_EQ(c.drives[0].boost_negative, 0.02);
  EXPECT_DOUBLE_EQ(c.drives[0].boost_knee, 0.14);
  EXPECT_DOUBLE_EQ(c.drives[0].boost_sharpness, 11.4);
  // Without the keys a drive is a plain dead band.
  EXPECT_EQ(c.drives[1].boost_positive, 0.0);
  EXPECT_EQ(c.drives[1].boost_negative, 0.0);
  EXPECT_GT(c.drives[1].boost_knee, 0.0);
  // The shipped file has them and loads.
  EXPECT_EQ(ErrorOf([] { RepoEmulatorConfig(); }), "no error");
}

TEST(EmulatorCommandMapConfig, OutOfRangeAndWrongTypeNameThePlace) {
  const std::string t = Replace(kEmulator, "boost_positive: 0.64", "boost_positive: -0.1");
  EXPECT_EQ(EmulatorError(t), "emulator.yaml:" + At(t, "-0.1") + ": emulator.drives[0].boost_positive: must be in [0, 5], got -0.1");
  const std::string t2 = Replace(kEmulator, "boost_knee: 0.14", "boost_knee: 0");
  EXPECT_EQ(EmulatorError(t2), "emulator.yaml:" + At(t2, "0, boost_sharpness") +
                                   ": emulator.drives[0].boost_knee: must be in [0.01, 2.5], got 0");
  const std::string t3 = Replace(kEmulator, "boost_sharpness: 11.4", "boost_sharpness: 200");
  EXPECT_EQ(EmulatorError(t3), "emulator.yaml:" + At(t3, "200}") +
                                   ": emulator.drives[0].boost_sharpness: must be in [0.5, 100], got 200");
  const std::string t4 = Replace(kEmulator, "boost_negative: 0.02", "boost_negative: lots");
  EXPECT_EQ(EmulatorError(t4), "emulator.yaml:" + At(t4, "lots") + ": emulator.drives[0].boost_negative: expected a number, got 'lots'");
  const std::string t5 = Replace(kEmulator, "boost_negative: 0.02", "boost_negtive: 0.02");
  EXPECT_THAT(EmulatorError(t5), StartsWith("emulator.yaml:" + At(t5, "boost_negtive") +
                                            ": emulator.drives[0].boost_negtive: unknown key"));
}

}  // namespace
}  // namespace rigmpc::test
