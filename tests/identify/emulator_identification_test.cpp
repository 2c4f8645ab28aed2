// The emulator's calibration check (docs/identify.md): the report's experiments, run on the
// emulator with config/emulator.yaml, give back the report's table; the static characteristic shows
// the stiction hysteresis; R1 and R5 pull against each other.
#include <gtest/gtest.h>

#include <cmath>

#include "identify_helpers.hpp"

namespace rigmpc::test {
namespace {

// The default emulator, config/emulator.yaml (with motor 1's command map: the validation's gain too).
class EmulatorIdentification : public ::testing::Test {
 protected:
  void SetUp() override {
    const EmulatorConfig cfg = RepoEmulatorConfig();
    for (const StepExperiment& e : ReportStepExperiments()) steps_.push_back(RunOnEmulator(cfg, e));
  }
  std::vector<IdentifiedStep> steps_;
};

TEST_F(EmulatorIdentification, RecoversTheReportsFourModels) {
  const PlantConfig report = ReportPlantConfig();
  const std::array<FirstOrderModel, 4> want{report.motors[0].positive, report.motors[0].negative,
                                            report.motors[1].positive, report.motors[1].negative};
  ASSERT_EQ(steps_.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const FirstOrderModel& got = steps_[i].model;
    SCOPED_TRACE(want[i].name);
    EXPECT_EQ(got.name, want[i].name);
    EXPECT_NEAR(got.A0, want[i].A0, 0.10 * want[i].A0);
    EXPECT_NEAR(got.tau, want[i].tau, 0.10 * want[i].tau);
    EXPECT_NEAR(got.op_command, want[i].op_command, 0.1);
    EXPECT_NEAR(got.op_speed, want[i].op_speed, 0.1);
    EXPECT_GT(steps_[i].fit.r2, 0.99);
    // The calibration leaves a margin: well inside the stated 10 % and 0.1 V.
    EXPECT_NEAR(got.A0, want[i].A0, 0.06 * want[i].A0);
    EXPECT_NEAR(got.tau, want[i].tau, 0.06 * want[i].tau);
    EXPECT_NEAR(got.op_speed, want[i].op_speed, 0.03);
  }
}

TEST_F(EmulatorIdentification, DeadZonesAreTheReports) {
  // |op_command| - |op_speed| / A0: 1.04 V for motor 1, 1.0 V for motor 2.
  EXPECT_NEAR(steps_[0].implied_dead_zone(), 1.04, 0.03);
  EXPECT_NEAR(steps_[1].implied_dead_zone(), 1.04, 0.03);
  EXPECT_NEAR(steps_[2].implied_dead_zone(), 1.0, 0.03);
  EXPECT_NEAR(steps_[3].implied_dead_zone(), 1.0, 0.03);
}

TEST(EmulatorValidation, GainIsAbout30Near1p2Volts) {
  // Section 1.4: from 1.2 V a 0.05 V step down; the report matched it with A0 = 30 and the same pole.
  // Motor 1's command map (steeper just past the dead band, nominal above a knee near 1.2 V) gives
  // about 29 there with G1+ at 24.88 + 2 % and the same pole (docs/identify.md): within 10 % of 30.
  const IdentifiedStep v = RunOnEmulator(RepoEmulatorConfig(), ReportValidationExperiment());
  EXPECT_NEAR(v.model.A0, 30.0, 0.1 * 30.0);
  EXPECT_NEAR(v.model.tau, 1.915, 0.15 * 1.915);
  EXPECT_GT(v.fit.r2, 0.99);
  EXPECT_GT(v.model.op_speed, 3.5);  // further up the characteristic than OP1+
}

TEST(EmulatorStatic, StictionHysteresisAndSaturation) {
  StaticExperiment e;
  e.command_step = 0.05;
  e.command_max = 2.0;
  const StaticCharacteristic sc = RunStaticOnEmulator(RepoEmulatorConfig(), e);
  // From rest nothing moves below the breakaway at 1.5 V (of motor 1) ...
  EXPECT_NEAR(sc.breakaway_positive, 1.5, 0.051);
  EXPECT_NEAR(sc.breakaway_negative, 1.5, 0.051);
  // ... but once moving, commands of 1.1 - 1.25 V hold unsaturated speeds, down to the dead zone.
  EXPECT_LE(sc.hold_positive, 1.1 + 1e-9);
  EXPECT_GE(sc.hold_positive, 0.9);
  EXPECT_LE(sc.hold_negative, 1.1 + 1e-9);
  for (const StaticPoint& p : sc.points) {
    const double a = std::abs(p.command);
    SCOPED_TRACE(p.command);
    if (a > 1.0 && a < 1.475) {
      EXPECT_LT(std::abs(p.speed_from_rest), 0.05);  // stuck
    }
    if (a > 1.075 && a < 1.275) {                                               // moving, unsaturated
      EXPECT_GT(std::abs(p.speed_from_motion), 1.0);
      EXPECT_LT(std::abs(p.speed_from_motion), 6.0);
    }
    if (a >= 1.55) {
      EXPECT_NEAR(p.speed_from_rest, p.speed_from_motion, 0.05) << p.command;
    }
  }
  // The speed saturates near +-6.5 V.
  EXPECT_NEAR(sc.max_speed, 6.5, 0.15);
  EXPECT_NEAR(sc.min_speed, -6.5, 0.15);
}

TEST(EmulatorStatic, BreakawayFromRestOnMotor1) {
  const EmulatorConfig cfg = RepoEmulatorConfig();
  for (const double u : {1.45, -1.45}) {
    RigEmulator emu(cfg, 0.005);
    for (int k = 0; k < 400; ++k) emu.Step({u, 0.0, 0.0, true});
    EXPECT_TRUE(emu.stuck()) << u;
    EXPECT_EQ(emu.speed(), 0.0);
  }
  for (const double u : {1.55, -1.55}) {
    RigEmulator emu(cfg, 0.005);
    for (int k = 0; k < 400; ++k) emu.Step({u, 0.0, 0.0, true});
    EXPECT_FALSE(emu.stuck()) << u;
    EXPECT_GT(u * emu.speed(), 1.0);
  }
}

// Time for the shaft to go from -6 V to +6 V with the commands held.
double TimeFromMinus6To6(double u1, double u2) {
  RigEmulator emu(RepoEmulatorConfig(), 0.005);
  emu.SetSpeed(-6.0);
  for (int k = 1; k <= 400; ++k) {
    emu.Step({u1, u2, 0.0, true});
    if (emu.speed() >= 6.0) return 0.005 * k;
  }
  return INFINITY;
}

TEST(EmulatorLimits, R1AndR5PullAgainstEachOther) {
  // docs/design.md, "Requirements": with +-2.5 V per motor, both motors take -6 V to +6 V well under
  // 0.5 s; motor 1 alone cannot.
  const double both = TimeFromMinus6To6(2.5, 2.5);
  const double alone = TimeFromMinus6To6(2.5, 0.0);
  EXPECT_LT(both, 0.4);
  EXPECT_GT(alone, 0.5);
  RecordProperty("both_motors_s", std::to_string(both));
  RecordProperty("motor1_alone_s", std::to_string(alone));
}

TEST(EmulatorLimits, BothMotorsSaturateNearTheLimit) {
  RigEmulator emu(RepoEmulatorConfig(), 0.005);
  for (int k = 0; k < 3000; ++k) emu.Step({2.5, 2.5, 0.0, true});
  EXPECT_GT(emu.speed(), 6.5);
  EXPECT_LT(emu.speed(), 7.2);  // below the supervisor's 7.5 V overspeed
}

// A rig with half the friction: the report's operating point of 1.13 V on motor 1 drives the
// shaft to the back-EMF limit, where a step of 0.13 V moves the speed by next to nothing. The fit
// says so instead of returning a gain near zero.
TEST(EmulatorStepExperiment, AnOperatingPointAtTheSpeedLimitIsRefused) {
  EmulatorConfig cfg = RepoEmulatorConfig();
  cfg.drives[0].dead_zone_positive *= 0.5;
  cfg.breakaway_command *= 0.5;
  const StepExperiment g1p = ReportStepExperiments()[0];
  ASSERT_GT(SteadySpeed(cfg, 1, g1p.u0()), 6.0);
  IdentLog log;
  try {
    RunOnEmulator(cfg, g1p, 0.005, &log);
    ADD_FAILURE() << "a saturated operating point was fitted";
  } catch (const StepExperimentError& e) {
    EXPECT_EQ(e.kind, StepExperimentError::Kind::kNoResponse);
    EXPECT_NE(std::string(e.what()).find("step experiment G1+: the step from 1.13"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("at the speed's limit"), std::string::npos) << e.what();
  }
  // With the rig's speed limit the operating speed alone says so.
  try {
    FitStepExperiment(log, g1p, 0.005, 6.5);
    ADD_FAILURE() << "an operating point at the speed's limit was fitted";
  } catch (const StepExperimentError& e) {
    EXPECT_EQ(e.kind, StepExperimentError::Kind::kNoResponse);
    EXPECT_NE(std::string(e.what()).find("of the speed's limit (6.50 V), where the back-EMF flattens the gain"),
              std::string::npos)
        << e.what();
  }
  // A step found in any log gets the same checks (`rigmpc identify --log` and `--scenario`).
  const std::vector<IdentifiedStep> found = IdentifySteps(log);
  ASSERT_FALSE(found.empty());
  EXPECT_THROW(CheckIdentifiedStep(found.front(), g1p.response_time, 0.005, 6.5, "G1+"), StepExperimentError);
  // And a stall at the operating point asks for more command.
  EmulatorConfig sticky = RepoEmulatorConfig();
  sticky.drives[0].dead_zone_positive = 1.3;
  try {
    RunOnEmulator(sticky, g1p);
    ADD_FAILURE() << "a stalled operating point was fitted";
  } catch (const StepExperimentError& e) {
    EXPECT_EQ(e.kind, StepExperimentError::Kind::kStalled) << e.what();
  }
}

}  // namespace
}  // namespace rigmpc::test
