// One test per fault (config/scenarios/faults/NAME.yaml), with the expected behaviour asserted:
//   ride through: the run reaches the scenario's end and the true speed stays within stated bounds
//     of the reference in the steady windows (>= 1 s after a reference change);
//   safe stop: the stop is requested within the configured ticks of the fault's start, the commands
//     reach zero within the supervisor's ramp and the drives end disabled, the loop's StopReason is
//     a fault (`rigmpc run` exits 1) and its message says what happened;
// and the log is complete (one record per tick) for every run.
#include <gtest/gtest.h>

#include <cmath>

#include "fault_run.hpp"

namespace rigmpc {
namespace {

using testing::FaultRig;
using testing::RunWithFaults;

const FaultRig& Rig() {
  static const FaultRig rig = FaultRig::Load();
  return rig;
}

Scenario Load(const std::string& name) {
  return LoadScenario(std::string(RIGMPC_SOURCE_DIR) + "/config/scenarios/faults/" + name + ".yaml");
}

testing::FaultRunResult RunFault(const std::string& scenario, const std::string& controller) {
  auto c = MakeController(controller, Rig().rig);
  const Scenario sc = Load(scenario);
  auto run = RunWithFaults(Rig(), *c, sc);
  // The log is complete: one record per tick, consecutive.
  EXPECT_EQ(run.dropped, 0);
  EXPECT_EQ(static_cast<long>(run.records.size()), run.loop.ticks);
  for (std::size_t i = 0; i < run.records.size(); ++i) {
    if (std::abs(run.records[i].t - static_cast<double>(i) * Rig().setup.plant.ts) > 1e-9) {
      ADD_FAILURE() << "record " << i << " has t = " << run.records[i].t;
      break;
    }
  }
  return run;
}

// max |y_true - r| over the steady windows: from `settle` s after a reference change to 0.15 s
// before the next (the MPC's preview moves before a step). The fault scenarios step at 0.2 s and 3 s.
double SteadyError(const std::vector<TickRecord>& recs, double settle = 1.0) {
  double worst = 0;
  for (const TickRecord& r : recs) {
    const bool steady = (r.t >= 0.2 + settle && r.t < 3.0 - 0.15) || r.t >= 3.0 + settle;
    if (steady) worst = std::max(worst, std::abs(r.y_true - r.r));
  }
  return worst;
}

// The same scenario without its faults: the baseline the ride-through bounds are relative to.
double CleanSteadyError(const std::string& scenario, const std::string& controller) {
  auto c = MakeController(controller, Rig().rig);
  Scenario sc = Load(scenario);
  sc.faults.clear();
  return SteadyError(RunWithFaults(Rig(), *c, sc).records);
}

// Ride through: to the scenario's end, the steady error at most `bound` V above the fault-free run's,
// and back within 0.05 V of the reference at the end.
void ExpectRideThrough(const testing::FaultRunResult& run, const std::string& scenario, const std::string& controller,
                       double bound) {
  EXPECT_EQ(run.loop.reason, StopReason::kScenarioEnd) << run.loop.message;
  EXPECT_EQ(run.loop.ticks, 1000);
  const double clean = CleanSteadyError(scenario, controller);
  EXPECT_LT(SteadyError(run.records), clean + bound) << "fault-free: " << clean;
  ASSERT_FALSE(run.records.empty());
  EXPECT_LT(std::abs(run.records.back().y_true - run.records.back().r), 0.05);
}

// The safe stop: requested within `max_ticks` of `fault_t`, commands at zero within the ramp, drives
// disabled, a fault reason.
void ExpectSafeStop(const testing::FaultRunResult& run, double fault_t, long max_ticks,
                    std::initializer_list<StopReason> reasons) {
  const double ts = Rig().setup.plant.ts;
  EXPECT_TRUE(IsFault(run.loop.reason));
  EXPECT_NE(std::find(reasons.begin(), reasons.end(), run.loop.reason), reasons.end())
      << "stopped for " << ToString(run.loop.reason) << ": " << run.loop.message;
  EXPECT_FALSE(run.loop.message.empty());
  const auto& recs = run.records;
  long stop_tick = -1;
  for (std::size_t i = 0; i < recs.size(); ++i)
    if (recs[i].supervisor_state >= static_cast<std::uint8_t>(SupervisorState::kStopping)) {
      stop_tick = static_cast<long>(i);
      break;
    }
  ASSERT_GE(stop_tick, 0) << "no safe stop";
  const long fault_tick = std::lround(fault_t / ts);
  EXPECT_GE(stop_tick, fault_tick);
  EXPECT_LE(stop_tick - fault_tick, max_ticks) << "the stop came late";
  // The ramp: 2.5 V at ramp_rate, one tick for the last step.
  const long ramp_ticks = std::lround(std::ceil(2.5 / (Rig().setup.supervisor.ramp_rate * ts))) + 1;
  EXPECT_LE(run.loop.ticks - 1 - stop_tick, ramp_ticks);
  for (std::size_t i = static_cast<std::size_t>(stop_tick) + 1; i < recs.size(); ++i) {
    EXPECT_LE(std::abs(recs[i].u1), std::abs(recs[i - 1].u1) + 1e-12) << "t = " << recs[i].t;
    EXPECT_LE(std::abs(recs[i].u2), std::abs(recs[i - 1].u2) + 1e-12) << "t = " << recs[i].t;
  }
  EXPECT_EQ(recs.back().u1, 0.0);
  EXPECT_EQ(recs.back().u2, 0.0);
  EXPECT_EQ(recs.back().supervisor_state, static_cast<std::uint8_t>(SupervisorState::kStopped));
  EXPECT_FALSE(run.last_applied.enable);
  EXPECT_EQ(run.last_applied.u1, 0.0);
  EXPECT_EQ(run.last_applied.u2, 0.0);
}

class EveryController : public ::testing::TestWithParam<const char*> {};
INSTANTIATE_TEST_SUITE_P(Faults, EveryController, ::testing::Values("mpc", "lqi", "pi"));

long BridgeStop() { return Rig().setup.supervisor.bridge_ticks + 1; }

// ---- ride through ----------------------------------------------------------------------------

TEST_P(EveryController, ShortDropoutIsBridged) {
  const auto run = RunFault("dropout", GetParam());
  EXPECT_EQ(run.active[static_cast<std::size_t>(FaultKind::kDropout)], 4);
  ExpectRideThrough(run, "dropout", GetParam(), 0.1);
}

TEST_P(EveryController, ShortNaNIsBridged) {
  const auto run = RunFault("nan", GetParam());
  EXPECT_EQ(run.active[static_cast<std::size_t>(FaultKind::kNaN)], 3);
  for (const TickRecord& r : run.records) ASSERT_TRUE(std::isfinite(r.y_hat) && std::isfinite(r.d_hat));
  ExpectRideThrough(run, "nan", GetParam(), 0.1);
}

TEST_P(EveryController, SpikesAreRejectedByTheGate) {
  const auto run = RunFault("spike", GetParam());
  ExpectRideThrough(run, "spike", GetParam(), 0.1);
  // A 2-3 V spike moves the true speed by less than 0.05 V.
  const auto clean = [&] {
    auto c = MakeController(GetParam(), Rig().rig);
    Scenario sc = Load("spike");
    sc.faults.clear();
    return RunWithFaults(Rig(), *c, sc).records;
  }();
  for (std::size_t i = 0; i < run.records.size(); ++i) {
    ASSERT_LT(std::abs(run.records[i].y_true - clean[i].y_true), 0.05) << "t = " << run.records[i].t;
  }
}

TEST_P(EveryController, NoiseBurstRidesThrough) {
  const auto run = RunFault("noise", GetParam());
  ExpectRideThrough(run, "noise", GetParam(), 0.25);
}

TEST_P(EveryController, RandomLossRidesThrough) {
  const auto run = RunFault("lost", GetParam());
  EXPECT_EQ(run.active[static_cast<std::size_t>(FaultKind::kLost)], 400);
  ExpectRideThrough(run, "lost", GetParam(), 0.1);
}

TEST_P(EveryController, DelayedSamplesRideThrough) {
  ExpectRideThrough(RunFault("delayed", GetParam()), "delayed", GetParam(), 0.1);
}

TEST_P(EveryController, DuplicatedSamplesRideThrough) {
  ExpectRideThrough(RunFault("duplicated", GetParam()), "duplicated", GetParam(), 0.1);
}

TEST_P(EveryController, DeadMotor2RidesThroughOnMotor1) {
  const auto run = RunFault("motor2_dead", GetParam());
  ExpectRideThrough(run, "motor2_dead", GetParam(), 0.1);
}

TEST_P(EveryController, PlantGain30PercentLowIsOffsetFree) {
  ExpectRideThrough(RunFault("gain_error", GetParam()), "gain_error", GetParam(), 0.1);
}

TEST_P(EveryController, PlantGain30PercentHighIsOffsetFree) {
  ExpectRideThrough(RunFault("gain_error_high", GetParam()), "gain_error_high", GetParam(), 0.1);
}

TEST_P(EveryController, ABlockedShaftIsATrackingErrorStop) {
  // From 2 s a 10 V brake holds the shaft: the speed falls from 5 V to 0 in about 0.1 s, |r - y| passes
  // the 3 V limit on the way, and 1.5 s later (tracking_error_time) the supervisor stops the run
  // instead of leaving both drives at full current on a stalled shaft.
  const auto run = RunFault("blocked", GetParam());
  const SupervisorConfig& sup = Rig().setup.supervisor;
  double off_track = -1;   // when |r - y_hat| first passed the limit
  for (const TickRecord& r : run.records)
    if (r.t >= 2.0 && std::abs(r.r - r.y_hat) > sup.tracking_error_limit) {
      off_track = r.t;
      break;
    }
  ASSERT_GT(off_track, 2.0);
  EXPECT_LT(off_track, 2.2);
  ExpectSafeStop(run, off_track, std::lround(sup.tracking_error_time / Rig().setup.plant.ts) + 1,
                 {StopReason::kTrackingError});
  EXPECT_NE(run.loop.message.find("tracking error: t = "), std::string::npos) << run.loop.message;
  EXPECT_NE(run.loop.message.find("for 1.50 s"), std::string::npos) << run.loop.message;
}

TEST_P(EveryController, BrakeBeyondBothMotorsSaturatesThenRecovers) {
  // 5 V of brake from 1.5 s to 2.5 s: more than both motors at 2.5 V can hold. The commands go to
  // the limits and the shaft stalls for 1 s (no stop: shorter than the supervisor's
  // 1.5 s tracking-error time); after the release the speed is back within 0.1 V of the reference within 0.3 s
  // (no integrator windup).
  const auto run = RunFault("brake_overload", GetParam());
  ExpectRideThrough(run, "brake_overload", GetParam(), 10.0);
  double recovered_at = -1;
  for (const TickRecord& r : run.records) {
    if (r.t < 2.5 || r.t >= 2.85) continue;
    if (std::abs(r.y_true - r.r) > 0.1) recovered_at = -1;
    else if (recovered_at < 0) recovered_at = r.t;
  }
  EXPECT_GT(recovered_at, 0) << "not back within 0.1 V before the next step";
  EXPECT_LT(recovered_at - 2.5, 0.3);
  int at_limit = 0;
  for (const TickRecord& r : run.records)
    if (r.t > 1.8 && r.t < 2.5 && r.u1 >= 2.5 - 1e-9) ++at_limit;
  EXPECT_GT(at_limit, 130) << "motor 1 did not push at its limit against the brake";
}

TEST(Faults, DeadMotor1RidesThroughOnMotor2WithMpcAndPi) {
  // Motor 2 takes over (the MPC through the disturbance estimate, the PI by its overflow sharing).
  // The LQI does not: see DeadMotor1StallsTheLqi.
  for (const char* c : {"mpc", "pi"}) {
    SCOPED_TRACE(c);
    ExpectRideThrough(RunFault("motor1_dead", c), "motor1_dead", c, 0.15);
  }
}

TEST(Faults, DeadMotor1StallsTheLqiAndTheTrackingCheckStopsIt) {
  // Documented limitation (docs/robustness.md): the LQI's anti-windup freezes its integrator once
  // motor 1 saturates, and motor 2's share of the gain is too small to hold the reference alone; the
  // speed falls to rest with motor 1 commanded at its limit. The supervisor's tracking check ends
  // that stall with a safe stop instead of running the scenario out.
  const auto run = RunFault("motor1_dead", "lqi");
  EXPECT_EQ(run.loop.reason, StopReason::kTrackingError) << run.loop.message;
  EXPECT_EQ(run.records.back().u1, 0.0);
  EXPECT_EQ(run.records.back().u2, 0.0);
  EXPECT_FALSE(run.last_applied.enable);
}

// ---- safe stop ---------------------------------------------------------------------------------

TEST_P(EveryController, LongDropoutStops) {
  ExpectSafeStop(RunFault("dropout_long", GetParam()), 2.0, BridgeStop(), {StopReason::kMeasurementLost});
}

TEST_P(EveryController, LastingNaNStops) {
  ExpectSafeStop(RunFault("nan_long", GetParam()), 2.0, BridgeStop(), {StopReason::kMeasurementLost});
}

TEST_P(EveryController, RigThatStopsAnsweringStops) {
  ExpectSafeStop(RunFault("no_reply", GetParam()), 2.0, BridgeStop(), {StopReason::kMeasurementLost});
}

TEST_P(EveryController, BusOffStops) {
  ExpectSafeStop(RunFault("bus_off", GetParam()), 2.0, BridgeStop(),
                 {StopReason::kMeasurementLost, StopReason::kRigFault});
}

TEST_P(EveryController, HeavyRandomLossStops) {
  const auto run = RunFault("lost_heavy", GetParam());
  ExpectSafeStop(run, 2.0, 200, {StopReason::kMeasurementLost});
}

TEST_P(EveryController, RigHeartbeatLossStopsWithItsMessage) {
  const auto run = RunFault("heartbeat_loss", GetParam());
  const long timeout_ticks = std::lround(0.3 / Rig().setup.plant.ts);
  ExpectSafeStop(run, 2.0, timeout_ticks + 1, {StopReason::kRigFault});
  EXPECT_NE(run.loop.message.find("heartbeat"), std::string::npos) << run.loop.message;
}

TEST_P(EveryController, StuckTachometerStops) {
  // Without the supervisor's stuck check the controllers drove the shaft to saturation on a
  // tachometer frozen at 3 V (found by this test; control/supervisor.cpp, stuck_ticks).
  const auto run = RunFault("stuck", GetParam());
  ExpectSafeStop(run, 2.0, Rig().setup.supervisor.stuck_ticks, {StopReason::kSensorFault});
  // Until the stop the shaft stayed near the reference (it did not run away on the frozen reading).
  for (const TickRecord& r : run.records) {
    if (r.supervisor_state >= static_cast<std::uint8_t>(SupervisorState::kStopping)) break;
    if (r.t >= 2.0) {
      ASSERT_LT(std::abs(r.y_true - r.r), 0.2) << "t = " << r.t;
    }
  }
}

// ---- the schedule itself -------------------------------------------------------------------------

TEST(FaultSchedule, ParsesDefaultsAndRejectsBadEntries) {
  const auto ok = ParseFaultSchedule(YamlNode::LoadString(
      "- {t: 1.0, kind: spike}\n- {t: 2.0, duration: 0.5, kind: motor_dead, magnitude: 1}\n", "f.yaml"));
  ASSERT_EQ(ok.size(), 2u);
  EXPECT_EQ(ok[0].kind, FaultKind::kSpike);
  EXPECT_EQ(ok[0].magnitude, 2.0);
  EXPECT_EQ(ok[0].duration, 0.0);
  EXPECT_TRUE(ok[0].ActiveAt(100.0));
  EXPECT_FALSE(ok[1].ActiveAt(2.5));
  EXPECT_TRUE(ok[1].ActiveAt(2.0));
  auto fails = [](const std::string& yaml, const std::string& what) {
    try {
      ParseFaultSchedule(YamlNode::LoadString(yaml, "f.yaml"));
      ADD_FAILURE() << "accepted " << yaml;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("f.yaml:"), std::string::npos) << e.what();
    }
  };
  fails("- {t: 1.0, kind: gremlins}\n", "unknown fault kind 'gremlins'");
  fails("- {t: 1.0, kind: motor_dead, magnitude: 3}\n", "magnitude");
  fails("- {t: 1.0, kind: delayed, magnitude: 1.5}\n", "whole number");
  fails("- {t: -1.0, kind: nan}\n", "t");
  fails("- {t: 1.0, kind: nan, colour: red}\n", "colour");
  for (int i = 0; i < kFaultKinds; ++i) {
    const auto k = static_cast<FaultKind>(i);
    EXPECT_EQ(ParseFaultKind(ToString(k)), k);
  }
}

TEST(FaultSchedule, ScenarioCarriesItsFaults) {
  const Scenario s = Load("spike");
  ASSERT_EQ(s.faults.size(), 4u);
  EXPECT_EQ(s.faults[2].magnitude, -3.0);
}

}  // namespace
}  // namespace rigmpc
