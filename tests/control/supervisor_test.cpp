// The supervisor's checks on their own (control/supervisor.hpp): overspeed needs consecutive
// samples, the tracking check stops a stalled shaft after its time, every stop says what it saw,
// and the new config keys are validated. The loop-level behaviour is in tests/faults.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "rigmpc/control/supervisor.hpp"

namespace rigmpc {
namespace {

using ::testing::HasSubstr;

constexpr double kTs = 0.005;

ControlLimits Limits() {
  ControlLimits l;
  l.u_min[0] = l.u_min[1] = -2.5;
  l.u_max[0] = l.u_max[1] = 2.5;
  return l;
}

PlantSample Fresh(long k, double speed) {
  PlantSample s;
  s.m.t = static_cast<double>(k) * kTs;
  s.m.speed = speed;
  s.status = SampleStatus::kFresh;
  return s;
}

TEST(SupervisorOverspeed, OneWildSampleIsNotAnOverspeed) {
  Supervisor sup(SupervisorConfig{}, Limits(), kTs);
  long k = 0;
  for (; k < 10; ++k) ASSERT_TRUE(sup.AcceptSample(Fresh(k, 5.0 + 0.001 * static_cast<double>(k))));
  EXPECT_TRUE(sup.AcceptSample(Fresh(k++, 8.0)));   // a spike above 7.5 V
  EXPECT_TRUE(sup.AcceptSample(Fresh(k++, 5.01)));
  EXPECT_TRUE(sup.AcceptSample(Fresh(k++, 8.0)));
  EXPECT_TRUE(sup.AcceptSample(Fresh(k++, 8.1)));
  EXPECT_FALSE(sup.stopping());
}

TEST(SupervisorOverspeed, ConsecutiveSamplesStopAndTheDetailSaysWhat) {
  Supervisor sup(SupervisorConfig{}, Limits(), kTs);
  for (long k = 0; k < 3; ++k) sup.AcceptSample(Fresh(100 + k, 7.6 + 0.01 * static_cast<double>(k)));
  ASSERT_TRUE(sup.stopping());
  EXPECT_EQ(sup.reason(), StopReason::kOverspeed);
  EXPECT_THAT(std::string(sup.detail()), HasSubstr("t = 0.510 s"));
  EXPECT_THAT(std::string(sup.detail()), HasSubstr("|speed| 7.620 V >= 7.5 V for 3 samples"));
}

TEST(SupervisorTracking, AStalledShaftStopsAfterTheConfiguredTime) {
  SupervisorConfig cfg;   // 3 V for 1.5 s
  Supervisor sup(cfg, Limits(), kTs);
  const long stall_ticks = static_cast<long>(cfg.tracking_error_time / kTs + 0.5);
  for (long k = 0; k < stall_ticks; ++k) {   // r = 5 V, the shaft held at 0
    sup.AcceptSample(Fresh(k, 0.0 + 0.001 * static_cast<double>(k % 7)));
    sup.CheckTracking(static_cast<double>(k) * kTs, 5.0, 0.0);
    ASSERT_FALSE(sup.stopping()) << "tick " << k;
  }
  sup.CheckTracking(static_cast<double>(stall_ticks) * kTs, 5.0, 0.0);
  ASSERT_TRUE(sup.stopping());
  EXPECT_EQ(sup.reason(), StopReason::kTrackingError);
  EXPECT_THAT(std::string(sup.detail()), HasSubstr("|r - y_hat| = |5.000 - 0.000| V >= 3 V for 1.50 s"));
}

TEST(SupervisorTracking, TheClockRestartsWheneverTheErrorComesBack) {
  Supervisor sup(SupervisorConfig{}, Limits(), kTs);
  double t = 0;
  for (int cycle = 0; cycle < 10; ++cycle) {   // 1.4 s off track, one tick back: never 1.5 s in a row
    for (int k = 0; k < 280; ++k, t += kTs) sup.CheckTracking(t, 6.0, 2.0);
    sup.CheckTracking(t, 6.0, 5.0);
    t += kTs;
  }
  EXPECT_FALSE(sup.stopping());
  sup.CheckTracking(t, 6.0, NAN);   // a NaN estimate is the sensor checks' business
  EXPECT_FALSE(sup.stopping());
}

TEST(SupervisorTracking, ZeroLimitTurnsItOff) {
  SupervisorConfig cfg;
  cfg.tracking_error_limit = 0;
  Supervisor sup(cfg, Limits(), kTs);
  for (int k = 0; k < 2000; ++k) sup.CheckTracking(k * kTs, 6.0, -6.0);
  EXPECT_FALSE(sup.stopping());
}

TEST(SupervisorStops, MeasurementLossAndNonFiniteCommandsSayWhatTheySaw) {
  Supervisor sup(SupervisorConfig{}, Limits(), kTs);   // bridge_ticks 5
  PlantSample missing;
  missing.m.t = 1.0;
  for (int k = 0; k < 6; ++k) sup.AcceptSample(missing);
  ASSERT_EQ(sup.reason(), StopReason::kMeasurementLost);
  EXPECT_THAT(std::string(sup.detail()), HasSubstr("6 samples in a row missing (bridge_ticks 5)"));

  Supervisor sup2(SupervisorConfig{}, Limits(), kTs);
  ControlOutput out;
  out.u[0] = NAN;
  sup2.LimitCommand(out);
  EXPECT_EQ(sup2.reason(), StopReason::kControllerFault);
  EXPECT_THAT(std::string(sup2.detail()), HasSubstr("a non-finite command"));
  EXPECT_EQ(out.u[0], 0.0);
}

TEST(SupervisorConfigParse, NewKeysAreValidated) {
  const auto parse = [](const std::string& extra) {
    return ParseSupervisorConfig(YamlNode::LoadString(
        "bridge_ticks: 5\noverspeed: 7.5\nmax_sample_speed: 10.0\nramp_rate: 50.0\n" + extra, "sup.yaml"));
  };
  const SupervisorConfig c = parse("overspeed_ticks: 4\ntracking_error_limit: 2.5\ntracking_error_time: 0.8\n");
  EXPECT_EQ(c.overspeed_ticks, 4);
  EXPECT_DOUBLE_EQ(c.tracking_error_limit, 2.5);
  EXPECT_DOUBLE_EQ(c.tracking_error_time, 0.8);
  EXPECT_EQ(parse("").overspeed_ticks, SupervisorConfig{}.overspeed_ticks);   // optional keys
  const auto error = [&](const std::string& extra) {
    try {
      parse(extra);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(error("overspeed_ticks: 0\n"), HasSubstr("sup.yaml:5:18: overspeed_ticks"));
  EXPECT_THAT(error("tracking_error_time: 0\n"), HasSubstr("tracking_error_time: must be > 0"));
  EXPECT_THAT(error("tracking_error_limit: -1\n"), HasSubstr("tracking_error_limit"));
}

}  // namespace
}  // namespace rigmpc
