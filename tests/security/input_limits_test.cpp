// Config and scenario files as a careless user (or an attacker) writes them: size limits, repeated
// keys, alias bombs, infeasible references, sines past Nyquist, and --set overrides whose errors
// name the override.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <fstream>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/model/hard_limits.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"

namespace rigmpc {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kSource = RIGMPC_SOURCE_DIR;
const std::string kRig = kSource + "/config/rig.yaml";

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/rigmpc_input_" + std::to_string(getpid()) + "_" + name;
}

template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

double SecondsOf(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ---- size ------------------------------------------------------------------------------------

TEST(InputSize, AFileOverOneMebibyteIsRefusedBeforeItIsParsed) {
  const std::string path = TempPath("big.yaml");
  {
    std::ofstream out(path);
    out << "duration: 1.0\nreference:\n  - {t: 0.0, hold: 1.0}\ndescription: \"";
    out << std::string(static_cast<std::size_t>(kMaxInputFileBytes) + 1, 'x') << "\"\n";
  }
  std::string error;
  const double s = SecondsOf([&] { error = ErrorOf([&] { LoadScenario(path); }); });
  EXPECT_THAT(error, StartsWith(path + ": "));
  EXPECT_THAT(error, HasSubstr("more than the 1048576 bytes (1 MiB) a config or scenario file may have"));
  EXPECT_LT(s, 0.5);
}

TEST(InputSize, TheLargestScenarioAllowedLoadsInBoundedTime) {
  // Just under 1 MiB of reference entries: the worst a scenario can make the loader do.
  const std::string path = TempPath("long_list.yaml");
  long entries = 0;
  {
    std::ofstream out(path);
    std::string text = "duration: 3600.0\nreference:\n";
    for (; text.size() < static_cast<std::size_t>(kMaxInputFileBytes) - 64; ++entries)
      text += "  - {t: " + std::to_string(0.01 * static_cast<double>(entries)) + ", hold: 1.5}\n";
    out << text;
  }
  Scenario sc;
  const double s = SecondsOf([&] { sc = LoadScenario(path); });
  std::printf("a %ld-entry scenario (just under 1 MiB) loaded in %.2f s\n", entries, s);
  EXPECT_EQ(static_cast<long>(sc.reference.segments().size()), entries);
  EXPECT_LT(s, 5.0);
}

TEST(InputSize, AnAliasBombIsNotExpanded) {
  std::string text = "a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n";
  for (int i = 1; i <= 12; ++i)   // 10^12 leaves if anything expanded it
    text += std::string("a") + std::to_string(i) + ": &a" + std::to_string(i) + " [*a" + std::to_string(i - 1) + ", *a" +
            std::to_string(i - 1) + ", *a" + std::to_string(i - 1) + ", *a" + std::to_string(i - 1) + "]\n";
  text += "duration: 1.0\nreference:\n  - {t: 0.0, hold: 1.0}\n";
  std::string error;
  const double s = SecondsOf([&] { error = ErrorOf([&] { ParseScenario(YamlNode::LoadString(text, "bomb.yaml"), "b"); }); });
  EXPECT_THAT(error, HasSubstr("a0: unknown key"));
  EXPECT_LT(s, 0.5);
}

// ---- repeated keys ---------------------------------------------------------------------------

TEST(DuplicateKeys, AKeyTwiceInOneMapIsAnErrorAtTheSecond) {
  EXPECT_EQ(ErrorOf([] {
              YamlNode::LoadString("duration: 1.0\nreference:\n  - {t: 0.0, hold: 1.0}\nduration: 9.0\n", "dup.yaml");
            }),
            "dup.yaml:4:1: duplicate key 'duration' (first at line 1): each key may appear once in a map");
  EXPECT_THAT(ErrorOf([] { YamlNode::LoadString("reference:\n  - {t: 0.0, hold: 1.0, hold: 2.0}\n", "flow.yaml"); }),
              StartsWith("flow.yaml:2:25: duplicate key 'hold'"));
  EXPECT_THAT(ErrorOf([] { YamlNode::LoadString("mpc:\n  horizon: 20\n  backend: dense\n  horizon: 50\n", "rig.yaml"); }),
              StartsWith("rig.yaml:4:3: duplicate key 'horizon' (first at line 2)"));
  // The same key in different maps is fine.
  EXPECT_EQ(ErrorOf([] { YamlNode::LoadString("a: {t: 1}\nb: {t: 2}\nc: [{t: 1}, {t: 2}]\n", "ok.yaml"); }), "no error");
}

TEST(DuplicateKeys, InAFileToo) {
  const std::string path = TempPath("dup_rig.yaml");
  std::ifstream in(kRig);
  std::stringstream s;
  s << in.rdbuf();
  std::ofstream(path) << s.str() << "plant:\n  ts: 0.01\n";
  EXPECT_THAT(ErrorOf([&] { LoadRigConfig(path); }), HasSubstr(": duplicate key 'plant' (first at line 4)"));
}

// ---- scenarios -------------------------------------------------------------------------------

std::string ScenarioError(const std::string& entry, const ScenarioLimits& limits = {}) {
  return ErrorOf([&] {
    ParseScenario(YamlNode::LoadString("duration: 2.0\nreference:\n  - {t: 0.0, hold: 0.0}\n" + entry, "s.yaml"), "s",
                  limits);
  });
}

TEST(Scenario, ReferencesBeyondTheSpeedLimitAreRefused) {
  EXPECT_EQ(ScenarioError("  - {t: 1.0, hold: 7.0}\n"), "s.yaml:4:20: reference[1].hold: must be in [-6.5, 6.5], got 7");
  EXPECT_THAT(ScenarioError("  - {t: 1.0, ramp: {to: -6.6, rate: 10}}\n"), HasSubstr("reference[1].ramp.to: must be in"));
  EXPECT_THAT(ScenarioError("  - {t: 1.0, sine: {offset: 6.0, amplitude: 1.0, freq_hz: 4}}\n"),
              HasSubstr("offset + amplitude must stay within +-6.5"));
  EXPECT_THAT(ScenarioError("  - {t: 1.0, hold: 6.0}\n", ScenarioLimits{0.005, 5.0}), HasSubstr("must be in [-5, 5]"));
  EXPECT_EQ(ScenarioError("  - {t: 1.0, hold: 6.5}\n"), "no error");
}

TEST(Scenario, SinesAtOrAboveNyquistAreRefused) {
  EXPECT_EQ(ScenarioError("  - {t: 1.0, sine: {offset: 0.0, amplitude: 1.0, freq_hz: 150}}\n"),
            "s.yaml:4:59: reference[1].sine.freq_hz: must be below the Nyquist frequency 100 Hz of the sample time, "
            "got 150");
  EXPECT_THAT(ScenarioError("  - {t: 1.0, sine: {offset: 0.0, amplitude: 1.0, freq_hz: 100}}\n"), HasSubstr("Nyquist"));
  EXPECT_THAT(ScenarioError("  - {t: 1.0, sine: {offset: 0.0, amplitude: 1.0, freq_hz: 60}}\n", ScenarioLimits{0.01, 6.5}),
              HasSubstr("Nyquist frequency 50 Hz"));
  EXPECT_EQ(ScenarioError("  - {t: 1.0, sine: {offset: 0.0, amplitude: 1.0, freq_hz: 99}}\n"), "no error");
}

// ---- --set -------------------------------------------------------------------------------------

std::string SetError(const std::string& path, const std::string& value) {
  return ErrorOf([&] { LoadSimulationSetup(LoadRigConfig(kRig, {{path, value}}), kSource + "/config/emulator.yaml"); });
}

TEST(Override, ErrorsNameTheOverrideNotTheTopOfTheFile) {
  EXPECT_EQ(SetError("supervisor.overspeed", "-1"),
            "--set supervisor.overspeed=-1: supervisor.overspeed: must be in (0, 10] (max_sample_speed: a faster "
            "sample is invalid, not an overspeed), got -1");
  EXPECT_EQ(SetError("mcp.horizon", "50"), "--set mcp.horizon=50: missing key 'mcp' (in the top level of " + kRig + ")");
  EXPECT_THAT(SetError("supervisor.ramp_rat", "5"),
              StartsWith("--set supervisor.ramp_rat=5: supervisor.ramp_rat: unknown key"));
  for (const std::string& e : {SetError("supervisor.overspeed", "-1"), SetError("supervisor.ramp_rat", "5")})
    EXPECT_THAT(e, ::testing::Not(HasSubstr(":1:1:")));
}

TEST(Override, MalformedKeyPathsAreErrors) {
  EXPECT_EQ(SetError("mpc..horizon", "5"), "--set mpc..horizon=5: empty key at character 5 of 'mpc..horizon'");
  EXPECT_THAT(SetError(".mpc", "5"), HasSubstr("empty key at character 1"));
  EXPECT_THAT(SetError("mpc.", "5"), HasSubstr("empty key at character 5"));
  EXPECT_EQ(SetError("plant.motors[99999999999999999999].tau", "1"),
            "--set plant.motors[99999999999999999999].tau=1: index [99999999999999999999] is too large");
  EXPECT_THAT(SetError("plant.motors[1", "1"), HasSubstr("bad index '[1'"));
  EXPECT_THAT(SetError("plant.motors]", "1"), HasSubstr("unexpected ']'"));
  EXPECT_THAT(SetError("plant.motors[2].tau", "1"), HasSubstr("no element 2 (it has 2)"));
}

TEST(Override, ASettingTheSolversCannotUseIsAConfigErrorWithItsKey) {
  // 1e-200 squared is 0: the Kalman filter's DARE would fail with no location.
  EXPECT_EQ(SetError("estimator.measurement_std", "1e-200"),
            "--set estimator.measurement_std=1e-200: estimator.measurement_std: must be in [1e-09, 1e+09], got 1e-200");
  EXPECT_THAT(SetError("estimator.speed_process_std", "1e300"), HasSubstr("estimator.speed_process_std: must be in [0, "));
}

}  // namespace
}  // namespace rigmpc
