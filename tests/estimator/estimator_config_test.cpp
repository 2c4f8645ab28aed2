// Every bad value of the `estimator:` section is a ConfigError naming file:line:col and the key path.
#include <gtest/gtest.h>

#include <string>

#include "estimator_test_util.hpp"

namespace rigmpc {
namespace {

EstimatorConfig Parse(const std::string& body) {
  const YamlNode root = YamlNode::LoadString("estimator:\n" + body, "rig.yaml");
  return ParseEstimatorConfig(root["estimator"]);
}

std::string ErrorOf(const std::string& body) {
  try {
    Parse(body);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(EstimatorConfig, ShippedConfigParsesAndMatchesTheDefaults) {
  const EstimatorConfig c = test::ShippedEstimator();
  const EstimatorConfig d;
  EXPECT_EQ(c.measurement_std, d.measurement_std);
  EXPECT_EQ(c.speed_process_std, d.speed_process_std);
  EXPECT_EQ(c.disturbance_process_std, d.disturbance_process_std);
  EXPECT_EQ(c.disturbance_trend_gain, d.disturbance_trend_gain);
  EXPECT_EQ(c.outlier_sigmas, d.outlier_sigmas);
  EXPECT_EQ(c.fault_after_rejections, d.fault_after_rejections);
  EXPECT_EQ(c.gain, d.gain);
  EXPECT_EQ(c.region_blend, d.region_blend);
  EXPECT_EQ(c.friction_size_std, d.friction_size_std);
  EXPECT_EQ(c.late_change_update, d.late_change_update);
  EXPECT_EQ(c.change_threshold, d.change_threshold);
  EXPECT_EQ(c.change_covariance, d.change_covariance);
  EXPECT_EQ(c.position.enabled, d.position.enabled);
  EXPECT_EQ(c.position.counts_per_volt_second, d.position.counts_per_volt_second);
  EXPECT_EQ(c.position.signs, d.position.signs);
  EXPECT_EQ(c.position.noise_counts, d.position.noise_counts);
}

TEST(EstimatorConfig, DefaultsFollowTheEmulatorsSensors) {
  const EmulatorConfig ec = test::ShippedEmulator();
  const EstimatorConfig d;
  const double tach = std::sqrt(ec.tach_noise_std * ec.tach_noise_std + ec.tach_quantum * ec.tach_quantum / 12.0);
  EXPECT_NEAR(d.measurement_std, tach, 1e-5);
  const double pos = std::sqrt(ec.position_noise_counts * ec.position_noise_counts + 1.0 / 12.0);
  EXPECT_NEAR(d.position.noise_counts, pos, 1e-3);
  EXPECT_EQ(d.position.counts_per_volt_second, ec.counts_per_volt_second);
}

TEST(EstimatorConfig, EmptySectionGivesTheDefaultsAndValuesAreRead) {
  const EstimatorConfig c = Parse(
      "  gain: time_varying\n  fault_after_rejections: 7\n  position: {enabled: true, signs: [-1, 1]}\n");
  EXPECT_EQ(c.gain, KalmanGainMode::kTimeVarying);
  EXPECT_EQ(c.fault_after_rejections, 7);
  EXPECT_TRUE(c.position.enabled);
  EXPECT_EQ(c.position.signs[0], -1.0);
  EXPECT_EQ(Parse("  {}\n").measurement_std, EstimatorConfig{}.measurement_std);
}

struct BadCase {
  std::string body;
  std::string where;   // "line:col: key.path"
  std::string what;
};

class EstimatorConfigError : public ::testing::TestWithParam<BadCase> {};

TEST_P(EstimatorConfigError, NamesFileLineColumnAndKey) {
  const BadCase& c = GetParam();
  const std::string msg = ErrorOf(c.body);
  EXPECT_NE(msg.find("rig.yaml:" + c.where), std::string::npos) << msg;
  EXPECT_NE(msg.find(c.what), std::string::npos) << msg;
}

INSTANTIATE_TEST_SUITE_P(
    AllKeys, EstimatorConfigError,
    ::testing::Values(
        BadCase{"  measurement_std: 0\n", "2:20: estimator.measurement_std", "must be > 0"},
        BadCase{"  measurement_std: -0.01\n", "2:20: estimator.measurement_std", "must be > 0"},
        BadCase{"  measurement_std: .nan\n", "2:20: estimator.measurement_std", "finite"},
        BadCase{"  measurement_std: abc\n", "2:20: estimator.measurement_std", "expected a number"},
        BadCase{"  speed_process_std: -1\n", "2:22: estimator.speed_process_std", "must be >= 0"},
        BadCase{"  disturbance_process_std: 0\n", "2:28: estimator.disturbance_process_std", "must be > 0"},
        BadCase{"  disturbance_trend_gain: 0.5\n", "2:27: estimator.disturbance_trend_gain", "must be in [0, 0.2]"},
        BadCase{"  disturbance_trend_gain: -0.01\n", "2:27: estimator.disturbance_trend_gain", "must be in [0, 0.2]"},
        BadCase{"  outlier_sigmas: 0.5\n", "2:19: estimator.outlier_sigmas", "must be in [1, 1000]"},
        BadCase{"  outlier_sigmas: 5000\n", "2:19: estimator.outlier_sigmas", "must be in [1, 1000]"},
        BadCase{"  fault_after_rejections: 0\n", "2:27: estimator.fault_after_rejections", "[1, 100000]"},
        BadCase{"  fault_after_rejections: 2.5\n", "2:27: estimator.fault_after_rejections",
                "expected an integer"},
        BadCase{"  friction_smoothing: 0\n", "2:23: estimator.friction_smoothing", "must be > 0"},
        BadCase{"  gain: fast\n", "2:9: estimator.gain", "expected steady_state or time_varying"},
        BadCase{"  gain: [1]\n", "2:9: estimator.gain", "expected a string"},
        BadCase{"  initial_speed_std: 0\n", "2:22: estimator.initial_speed_std", "must be > 0"},
        BadCase{"  initial_disturbance_std: -1\n", "2:28: estimator.initial_disturbance_std", "must be > 0"},
        BadCase{"  region_blend: -0.1\n", "2:17: estimator.region_blend", "must be in [0, 1]"},
        BadCase{"  region_blend: 2\n", "2:17: estimator.region_blend", "must be in [0, 1]"},
        BadCase{"  friction_size_std: 1.5\n", "2:22: estimator.friction_size_std", "must be in [0, 1]"},
        BadCase{"  friction_size_std: -0.1\n", "2:22: estimator.friction_size_std", "must be in [0, 1]"},
        BadCase{"  late_change_update: maybe\n", "2:23: estimator.late_change_update", "expected true or false"},
        BadCase{"  change_covariance: 1.5\n", "2:22: estimator.change_covariance", "expected true or false"},
        BadCase{"  measurment_std: 0.01\n", "2:3: estimator.measurment_std", "unknown key"},
        BadCase{"  position: 3\n", "2:13: estimator.position", "expected a map"},
        BadCase{"  position:\n    enabled: maybe\n", "3:14: estimator.position.enabled", "expected true or false"},
        BadCase{"  position:\n    counts_per_volt_second: 0\n", "3:29: estimator.position.counts_per_volt_second",
                "must be > 0"},
        BadCase{"  position:\n    signs: [1]\n", "3:12: estimator.position.signs", "expected 2 signs"},
        BadCase{"  position:\n    signs: [1, 0.5]\n", "3:16: estimator.position.signs[1]", "must be 1 or -1"},
        BadCase{"  position:\n    signs: 1\n", "3:12: estimator.position.signs", "expected a list"},
        BadCase{"  position:\n    noise_counts: 0\n", "3:19: estimator.position.noise_counts", "must be > 0"},
        BadCase{"  position:\n    scale: 200\n", "3:5: estimator.position.scale", "unknown key"}));

TEST(EstimatorConfig, ConstructorRejectsBadValuesToo) {
  const PlantConfig plant = test::ShippedPlant();
  EstimatorConfig c;
  c.measurement_std = 0;
  EXPECT_THROW(SpeedEstimator(plant, c), std::invalid_argument);
  c = EstimatorConfig{};
  c.position.signs = {1.0, 0.0};
  EXPECT_THROW(SpeedEstimator(plant, c), std::invalid_argument);
  c = EstimatorConfig{};
  c.friction_size_std = std::nan("");
  EXPECT_THROW(SpeedEstimator(plant, c), std::invalid_argument);
  c = EstimatorConfig{};
  c.disturbance_trend_gain = std::nan("");
  EXPECT_THROW(SpeedEstimator(plant, c), std::invalid_argument);
}

}  // namespace
}  // namespace rigmpc
