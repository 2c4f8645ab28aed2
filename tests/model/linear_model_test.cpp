// The report's numbers as test vectors (docs/design.md), and the ZOH against its scalar closed form.
#include <gtest/gtest.h>

#include <cmath>

#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {
namespace {

void ExpectSig4(double expected, double actual) {
  // Four significant digits: a relative error below half a unit in the fourth digit.
  EXPECT_NEAR(actual, expected, 0.5e-3 * std::abs(expected)) << "expected " << expected;
}

TEST(CombinedModel, ReportEquation39) {
  const ScalarModel m = CombinedModel(ReportPlantConfig(), Region::kPositive);
  ExpectSig4(-0.5552, m.a);
  ExpectSig4(12.99, m.B(0));
  ExpectSig4(11.48, m.B(1));
}

TEST(CombinedModel, ExactZohNotTheReportsSignSlip) {
  const DiscreteScalarModel d = Discretize(CombinedModel(ReportPlantConfig(), Region::kPositive), 0.005);
  ExpectSig4(0.99723, d.Ad);   // the report prints 1.0028 = exp(-a Ts)
  EXPECT_LT(d.Ad, 1.0);
  ExpectSig4(0.06487, d.Bd(0));
  ExpectSig4(0.05730, d.Bd(1));
}

TEST(DiscretizeZoh, MatchesScalarClosedForm) {
  for (double a : {-3.0, -0.5552, -1e-3, 0.2}) {
    for (double ts : {0.001, 0.005, 0.1}) {
      ScalarModel m;
      m.a = a;
      m.B << 2.0, -0.5;
      const DiscreteScalarModel d = Discretize(m, ts);
      EXPECT_NEAR(d.Ad, std::exp(a * ts), 1e-14);
      const double integral = (std::exp(a * ts) - 1.0) / a;  // int_0^ts e^{a s} ds
      EXPECT_NEAR(d.Bd(0), 2.0 * integral, 1e-13);
      EXPECT_NEAR(d.Bd(1), -0.5 * integral, 1e-13);
    }
  }
}

TEST(DiscretizeZoh, DiagonalPerMotorModel) {
  const PlantConfig p = ReportPlantConfig();
  const PerMotorModel m = PerMotorStateSpace(p.motors[0].positive, p.motors[1].positive);
  const auto [Ad, Bd] = DiscretizeZoh(m.A, m.B, 0.005);
  for (int i = 0; i < 2; ++i) {
    const FirstOrderModel& g = p.motors[static_cast<std::size_t>(i)].positive;
    EXPECT_NEAR(Ad(i, i), std::exp(-0.005 / g.tau), 1e-14);
    EXPECT_NEAR(Bd(i, i), g.A0 * (1.0 - std::exp(-0.005 / g.tau)), 1e-12);
  }
  EXPECT_EQ(Ad(0, 1), 0.0);
  EXPECT_EQ(Bd(1, 0), 0.0);
}

TEST(DiscretizeZoh, RejectsBadArguments) {
  EXPECT_THROW(DiscretizeZoh(Eigen::MatrixXd::Zero(2, 3), Eigen::MatrixXd::Zero(2, 1), 0.1),
               std::invalid_argument);
  EXPECT_THROW(DiscretizeZoh(Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Zero(1, 1), 0.0),
               std::invalid_argument);
}

TEST(Region, BySignOfSpeed) {
  EXPECT_EQ(RegionOf(0.0), Region::kPositive);
  EXPECT_EQ(RegionOf(1.0), Region::kPositive);
  EXPECT_EQ(RegionOf(-1e-9), Region::kNegative);
  const ScalarModel neg = CombinedModel(ReportPlantConfig(), Region::kNegative);
  EXPECT_NEAR(neg.a, -(1.85 + 2.09) / (2 * 1.85 * 2.09), 1e-15);
}

TEST(RigConfig, ShippedFileIsTheReport) {
  const RigConfigFile cfg = LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml");
  const PlantConfig r = ReportPlantConfig();
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(cfg.plant.motors[i].positive.A0, r.motors[i].positive.A0);
    EXPECT_EQ(cfg.plant.motors[i].negative.tau, r.motors[i].negative.tau);
    EXPECT_EQ(cfg.plant.motors[i].command_max, 2.5);
  }
  EXPECT_EQ(cfg.plant.ts, 0.005);
  EXPECT_EQ(cfg.plant.speed_limit, 6.5);
}

}  // namespace
}  // namespace rigmpc
