// The baselines on the emulator reproduce the report in kind: LQI lags at 4 Hz (the report
// measured -4.84 dB, -57.6 deg on the rig), PI with the report's kp = 24 rings, LQR keeps an offset
// (no integrator against the ~1.04 V dead zone), anti-windup matters; plus the factory and the
// time-optimal bound. Short scenarios keep this suite at about a second.
#include <gtest/gtest.h>

#include <cmath>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/metrics.hpp"
#include "rigmpc/control/pi.hpp"
#include "rigmpc/control/time_optimal.hpp"

namespace rigmpc {
namespace {

class Baselines : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cfg_ = new RigConfigFile(LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml"));
    setup_ = new SimulationSetup(
        LoadSimulationSetup(RIGMPC_SOURCE_DIR "/config/rig.yaml", RIGMPC_SOURCE_DIR "/config/emulator.yaml"));
  }
  static void TearDownTestSuite() {
    delete cfg_;
    delete setup_;
  }
  static Scenario Make(const std::string& yaml) {
    return ParseScenario(YamlNode::LoadString(yaml, "test.yaml"), "test");
  }
  static RunMetrics Run(const std::string& controller, const Scenario& sc, SimulationRun* out = nullptr) {
    const auto c = MakeController(controller, *cfg_);
    SimulationRun run = Simulate(*c, *setup_, sc);
    EXPECT_EQ(run.loop.reason, StopReason::kScenarioEnd) << controller << ": " << run.loop.message;
    MetricsOptions o;
    o.step_bound = MakeTimeOptimalBound(setup_->emulator, setup_->plant);
    RunMetrics m = ComputeMetrics(run.records, sc, o);
    if (out) *out = std::move(run);
    return m;
  }
  static RigConfigFile* cfg_;
  static SimulationSetup* setup_;
};
RigConfigFile* Baselines::cfg_ = nullptr;
SimulationSetup* Baselines::setup_ = nullptr;

TEST_F(Baselines, FactoryKnowsTheBaselinesAndRejectsOthers) {
  const auto names = ControllerNames();
  for (const char* n : {"pi", "pi_report", "lqr", "lqi"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    EXPECT_EQ(MakeController(n, *cfg_)->name(), n);
  }
  try {
    MakeController("pid", *cfg_);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pi, pi_report, lqr, lqi"), std::string::npos) << e.what();
  }
}

TEST_F(Baselines, LqiLagsAt4Hz) {
  const Scenario sc = Make(R"(
duration: 3.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 1.0, sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}
)");
  const RunMetrics lqi = Run("lqi", sc);
  ASSERT_EQ(lqi.sines.size(), 1u);
  // The report's rig: -4.84 dB, -57.6 deg. The emulator: about -1 dB, -50 deg, far from the
  // "within 1 dB and 10 deg" the MPC is to reach: the reference enters only through the integrator.
  EXPECT_LT(lqi.sines[0].gain_db, 0.0);
  EXPECT_LT(lqi.sines[0].phase_deg, -30.0);
  EXPECT_GT(lqi.sines[0].phase_deg, -90.0);
  // The PI, whose reference enters through kp too, lags far less.
  const RunMetrics pi = Run("pi", sc);
  EXPECT_GT(pi.sines[0].phase_deg, lqi.sines[0].phase_deg + 20.0);
}

TEST_F(Baselines, ReportKpRingsWhereTheSixDecibelKpDoesNot) {
  const Scenario sc = Make(R"(
duration: 2.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 1.2, hold: 3.5}
)");
  const RunMetrics pi = Run("pi", sc), report = Run("pi_report", sc);
  // The pole at -0.56 turns the tachometer noise into 100 Hz chatter of the command.
  EXPECT_GT(report.u_tv_per_s, 1.5 * pi.u_tv_per_s);
}

TEST_F(Baselines, LqrKeepsAnOffsetTheIntegratorsRemove) {
  const Scenario sc = Make("duration: 2.5\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.2, hold: 3.0}\n");
  const RunMetrics lqr = Run("lqr", sc), lqi = Run("lqi", sc), pi = Run("pi", sc);
  EXPECT_GT(lqr.rms_error_steady, 0.3);  // the dead zone, uncompensated
  EXPECT_LT(lqi.rms_error_steady, 0.05);
  EXPECT_LT(pi.rms_error_steady, 0.05);
  EXPECT_TRUE(std::isnan(lqr.steps[0].settling_s));
  EXPECT_LT(lqi.steps[0].settling_s, 1.0);
}

TEST_F(Baselines, AntiWindupShortensTheLargeStep) {
  const Scenario sc = Make("duration: 2.0\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.1, hold: 5.0}\n");
  PiConfig c = ParsePiConfig(cfg_->root["pi"]);
  c.sharing = MotorSharing::kMotor1;
  PiController with("pi", DesignPi(setup_->plant, c), CommandLimits(setup_->plant));
  c.anti_windup = false;
  PiController without("pi", DesignPi(setup_->plant, c), CommandLimits(setup_->plant));
  MetricsOptions o;
  const RunMetrics a = ComputeMetrics(Simulate(with, *setup_, sc).records, sc, o);
  const RunMetrics b = ComputeMetrics(Simulate(without, *setup_, sc).records, sc, o);
  EXPECT_LT(a.steps[0].overshoot_pct, 2.0);
  EXPECT_GT(b.steps[0].overshoot_pct, 5.0 + a.steps[0].overshoot_pct);
}

TEST_F(Baselines, TimeOptimalBoundIsALowerBound) {
  const PlantConfig& p = setup_->plant;
  const double b06 = TimeOptimalSettling(setup_->emulator, p, 0.0, 6.0, 0.0, 0.12);
  const double b66 = TimeOptimalSettling(setup_->emulator, p, -6.0, 6.0, 0.0, 0.24);
  EXPECT_GT(b06, 0.05);
  EXPECT_GT(b66, b06);
  EXPECT_LT(b66, 0.5);  // both motors together can meet R1 on the hardest step
  // Motor 1 alone is much slower (R1 and R5 pull against each other: docs/design.md, "Requirements").
  PlantConfig one = p;
  one.motors[1].command_min = -1e-9;
  one.motors[1].command_max = 1e-9;
  const double b66_one = TimeOptimalSettling(setup_->emulator, one, -6.0, 6.0, 0.0, 0.24);
  EXPECT_GT(b66_one, 1.3 * b66);
  EXPECT_GT(b66_one, 0.5);
  const Scenario sc = Make("duration: 1.5\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.1, hold: 6.0}\n");
  for (const char* c : {"pi", "lqi"}) {
    const RunMetrics m = Run(c, sc);
    EXPECT_NEAR(m.steps[0].bound_s, b06, 1e-12);
    EXPECT_GT(m.steps[0].settling_ratio, 0.95) << c;
  }
}

}  // namespace
}  // namespace rigmpc
