// Careless configs and a stalled shaft: the hard limits hold at load and at run time, a safe stop
// always ends (and a signal during one ends it at once), a held shaft is stopped at any reference.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/io/fault_plant.hpp"
#include "rigmpc/io/io_config.hpp"
#include "rigmpc/model/hard_limits.hpp"

namespace rigmpc {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kSource = RIGMPC_SOURCE_DIR;
const std::string kRig = kSource + "/config/rig.yaml";
const std::string kEmulator = kSource + "/config/emulator.yaml";

std::string LoadError(const std::vector<ConfigOverride>& overrides, const std::string& rig = kRig) {
  try {
    LoadSimulationSetup(LoadRigConfig(rig, overrides), kEmulator);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

struct EditedRig {
  std::string path;
  std::string text;
  /// "LINE:COL" of the first `needle` in the text.
  std::string At(const std::string& needle) const {
    const std::size_t pos = text.find(needle);
    const std::size_t line_start = text.rfind('\n', pos) + 1;
    return std::to_string(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n') + 1) + ":" +
           std::to_string(pos - line_start + 1);
  }
};

// config/rig.yaml with one text replaced, as a file of its own.
EditedRig EditRig(const std::string& from, const std::string& to, const std::string& name) {
  std::ifstream in(kRig);
  std::stringstream s;
  s << in.rdbuf();
  EditedRig out{::testing::TempDir() + "/rigmpc_" + name + ".yaml", s.str()};
  const std::size_t at = out.text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  out.text.replace(at, from.size(), to);
  std::ofstream(out.path) << out.text;
  return out;
}

// ---- hard limits ---------------------------------------------------------------------------

TEST(HardLimits, NoConfigExceedsThemAndTheErrorNamesTheKey) {
  EXPECT_THAT(LoadError({{"plant.motors[0].command_limits", "[-1e6, 1e6]"}}),
              StartsWith("--set plant.motors[0].command_limits=[-1e6, 1e6]: plant.motors[0].command_limits: must lie "
                         "within the drive rating [-2.5, 2.5]"));
  EXPECT_THAT(LoadError({{"supervisor.overspeed", "1e308"}}),
              StartsWith("--set supervisor.overspeed=1e308: supervisor.overspeed: must be in (0, 10]"));
  EXPECT_THAT(LoadError({{"supervisor.max_sample_speed", "50"}}), HasSubstr("the tachometer's range"));
  EXPECT_THAT(LoadError({{"plant.speed_limit", "1e308"}}),
              StartsWith("--set plant.speed_limit=1e308: plant.speed_limit: must be in (0, 6.5]"));
  EXPECT_THAT(LoadError({{"supervisor.max_stop_time", "5"}}), HasSubstr("supervisor.max_stop_time: must be in"));
  EXPECT_THAT(LoadError({{"supervisor.stall_command", "3"}}), HasSubstr("the drive rating"));
}

TEST(HardLimits, InTheFileTheErrorSaysFileLineAndColumn) {
  const EditedRig rig = EditRig("    - command_limits: [-2.5, 2.5]\n      dead_zone: 1.04",
                                "    - command_limits: [-3.0, 3.0]\n      dead_zone: 1.04", "wide_limits");
  EXPECT_EQ(LoadError({}, rig.path), rig.path + ":" + rig.At("[-3.0, 3.0]") +
                                         ": plant.motors[0].command_limits: must lie within the drive rating [-2.5, "
                                         "2.5] (a hard limit), got [-3, 3]");
  const EditedRig wide = EditRig("u1: {offset: 0, type: int16, scale: 0.001, range: [-2.5, 2.5]}",
                                 "u1: {offset: 0, type: int16, scale: 0.001, range: [-10.0, 10.0]}", "wide_frame");
  try {
    IoConfigOf(LoadRigConfig(wide.path).root);
    ADD_FAILURE() << "a 10 V command range was accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(std::string(e.what()), StartsWith(wide.path + ":" + wide.At("[-10.0, 10.0]") +
                                                  ": io.frames.commands.fields.u1.range: must lie within the drive "
                                                  "rating [-2.5, 2.5], got [-10, 10]"));
  }
}

TEST(HardLimits, TheSupervisorHoldsThemWhateverLimitsItIsGiven) {
  ControlLimits wide;
  wide.u_min[0] = wide.u_min[1] = -1e6;
  wide.u_max[0] = wide.u_max[1] = 1e6;
  Supervisor sup(SupervisorConfig{}, wide, 0.005);
  ControlOutput out;
  out.u[0] = 25.9;
  out.u[1] = -25.9;
  sup.LimitCommand(out);
  EXPECT_EQ(out.u[0], kDriveRating);
  EXPECT_EQ(out.u[1], -kDriveRating);
}

// ---- a safe stop always ends ------------------------------------------------------------------

TEST(SafeStop, ARampTooSlowForTheStopTimeIsAConfigError) {
  EXPECT_THAT(LoadError({{"supervisor.ramp_rate", "1e-300"}}),
              StartsWith("--set supervisor.ramp_rate=1e-300: supervisor.ramp_rate: must be at least 2.5 V/s, so that a "
                         "safe stop from 2.5 V ends within max_stop_time 1 s"));
  EXPECT_THAT(LoadError({{"supervisor.max_stop_time", "0.1"}, {"supervisor.ramp_rate", "20"}}),
              HasSubstr("must be at least 25 V/s"));
  EXPECT_EQ(LoadError({{"supervisor.ramp_rate", "2.5"}}), "no error");
}

long TicksToStop(Supervisor& sup, RigCommand c) {
  sup.RequestStop(StopReason::kMeasurementLost);
  for (long k = 1; k <= 100000; ++k) {
    c = sup.StopCommand(c);
    if (sup.state() == SupervisorState::kStopped) {
      EXPECT_FALSE(c.enable);
      EXPECT_EQ(c.u1, 0.0);
      EXPECT_EQ(c.u2, 0.0);
      return k;
    }
  }
  return -1;
}

TEST(SafeStop, EndsWithinMaxStopTimeWhateverTheRampAndTheCommand) {
  SupervisorConfig cfg;
  cfg.ramp_rate = 1e-300;   // built by hand, past the loader's check
  Supervisor sup(cfg, ControlLimits{}, 0.005);
  const long limit = std::lround(kMaxStopTime / 0.005);
  EXPECT_LE(TicksToStop(sup, RigCommand{2.5, -2.5, 0.0, true}), limit);
  sup.Reset();
  EXPECT_LE(TicksToStop(sup, RigCommand{25.9, 1e300, 0.0, true}), limit);   // beyond any limit
  sup.Reset();
  const long slowest = TicksToStop(sup, RigCommand{0.5, 0.0, 0.0, true});   // the slowest ramp: 2.5 V/s
  EXPECT_GE(slowest, 40);
  EXPECT_LE(slowest, 41);
}

// Counts a "signal" at chosen ticks of the loop, as rigmpc run's handler counts SIGINT.
class SignalAt final : public StatusListener {
 public:
  explicit SignalAt(std::atomic<int>& signals) : signals_(signals) {}
  std::vector<long> at_ticks;           // absolute ticks
  long after_stop{-1};                  // or this many ticks into a stop
  long signalled_tick{-1};
  void OnTick(long k, const TickRecord& r, long) noexcept override {
    if (stop_tick_ < 0 && r.supervisor_state >= static_cast<std::uint8_t>(SupervisorState::kStopping)) stop_tick_ = k;
    bool now = std::find(at_ticks.begin(), at_ticks.end(), k) != at_ticks.end();
    now = now || (after_stop >= 0 && stop_tick_ >= 0 && k == stop_tick_ + after_stop);
    if (now) {
      signals_.fetch_add(1);
      signalled_tick = k;
    }
  }

 private:
  std::atomic<int>& signals_;
  long stop_tick_{-1};
};

struct LoopRun {
  LoopResult result;
  std::vector<TickRecord> records;
};

LoopRun RunScenario(const SimulationSetup& setup, const std::string& controller_name, const Scenario& sc,
            StatusListener* status = nullptr, const std::atomic<int>* signals = nullptr) {
  const RigConfigFile rig = LoadRigConfig(kRig);
  auto controller = MakeController(controller_name, rig);
  RigEmulator emulator(setup.emulator, setup.plant.ts);
  EmulatorPlant inner(emulator);
  FaultPlantOptions fo;
  fo.ts = setup.plant.ts;
  FaultPlant plant(inner, sc.faults, fo);
  EstimatorConfig ec = setup.estimator;
  ec.friction_model = controller->uses_friction_model();
  SpeedEstimator estimator(setup.plant, ec);
  Supervisor supervisor(setup.supervisor, CommandLimits(setup.plant), setup.plant.ts);
  LoopOptions opt;
  opt.clock = ClockMode::kFast;
  opt.ts = setup.plant.ts;
  opt.status = status;
  opt.signals = signals;
  VectorSink sink(static_cast<std::size_t>(sc.Ticks(setup.plant.ts)) + 2000);
  LoopRun run;
  run.result = RunLoop(plant, estimator, *controller, supervisor, sc, opt, sink);
  run.records = sink.records();
  return run;
}

Scenario FromText(const std::string& yaml) { return ParseScenario(YamlNode::LoadString(yaml, "test.yaml"), "test"); }

TEST(SafeStop, ASignalDuringAStopEndsItAtOnce) {
  // The rig stops answering at 1 s; with the slowest ramp allowed the stop would take up to 1 s.
  // A SIGINT 5 ticks into it ends it on the next tick: zero, disabled.
  SimulationSetup setup = LoadSimulationSetup(kRig, kEmulator);
  setup.supervisor.ramp_rate = 2.5;
  const Scenario sc = FromText(
      "duration: 3.0\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.2, hold: 5.0}\nfaults:\n  - {t: 1.0, kind: no_reply}\n");
  std::atomic<int> signals{0};
  SignalAt listener(signals);
  listener.after_stop = 5;
  const LoopRun run = RunScenario(setup, "mpc", sc, &listener, &signals);
  ASSERT_GE(listener.signalled_tick, 0) << "no stop to signal into";
  EXPECT_EQ(run.result.reason, StopReason::kMeasurementLost) << run.result.message;   // the cause stays
  EXPECT_LE(run.result.ticks, listener.signalled_tick + 2);
  const TickRecord& last = run.records.back();
  EXPECT_EQ(last.u1, 0.0);
  EXPECT_EQ(last.u2, 0.0);
  EXPECT_EQ(last.supervisor_state, static_cast<std::uint8_t>(SupervisorState::kStopped));
}

// The same through LoopOptions::stop_request, a flag a handler sets once.
class FlagDuringStop final : public StatusListener {
 public:
  explicit FlagDuringStop(std::atomic<bool>& flag) : flag_(flag) {}
  long set_tick{-1};
  void OnTick(long k, const TickRecord& r, long) noexcept override {
    if (set_tick < 0 && r.supervisor_state >= static_cast<std::uint8_t>(SupervisorState::kStopping)) {
      flag_.store(true);
      set_tick = k;
    }
  }

 private:
  std::atomic<bool>& flag_;
};

TEST(SafeStop, AStopRequestDuringAStopEndsItAtOnce) {
  SimulationSetup setup = LoadSimulationSetup(kRig, kEmulator);
  setup.supervisor.ramp_rate = 2.5;
  const Scenario sc = FromText(
      "duration: 3.0\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.2, hold: 5.0}\nfaults:\n  - {t: 1.0, kind: no_reply}\n");
  std::atomic<bool> flag{false};
  FlagDuringStop listener(flag);
  const RigConfigFile rig = LoadRigConfig(kRig);
  auto controller = MakeController("mpc", rig);
  RigEmulator emulator(setup.emulator, setup.plant.ts);
  EmulatorPlant inner(emulator);
  FaultPlantOptions fo;
  fo.ts = setup.plant.ts;
  FaultPlant plant(inner, sc.faults, fo);
  SpeedEstimator estimator(setup.plant, setup.estimator);
  Supervisor supervisor(setup.supervisor, CommandLimits(setup.plant), setup.plant.ts);
  LoopOptions opt;
  opt.ts = setup.plant.ts;
  opt.status = &listener;
  opt.stop_request = &flag;
  VectorSink sink(2000);
  const LoopResult result = RunLoop(plant, estimator, *controller, supervisor, sc, opt, sink);
  ASSERT_GE(listener.set_tick, 0);
  EXPECT_LE(result.ticks, listener.set_tick + 2);
  EXPECT_EQ(sink.records().back().u1, 0.0);
}

TEST(SafeStop, ASignalWhileRunningRampsAndASecondEndsItAtOnce) {
  SimulationSetup setup = LoadSimulationSetup(kRig, kEmulator);
  setup.supervisor.ramp_rate = 2.5;   // 1 s from full command
  const Scenario sc = FromText("duration: 3.0\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.2, hold: 6.0}\n");
  std::atomic<int> signals{0};
  SignalAt listener(signals);
  listener.at_ticks = {200, 205};
  const LoopRun run = RunScenario(setup, "mpc", sc, &listener, &signals);
  EXPECT_EQ(run.result.reason, StopReason::kSignal);
  EXPECT_GT(run.records[203].u1, 0.0);   // ramping after the first
  EXPECT_LE(run.result.ticks, 207);      // ended after the second
  EXPECT_EQ(run.records.back().u1, 0.0);
}

// ---- a held shaft -------------------------------------------------------------------------------

class EveryController : public ::testing::TestWithParam<const char*> {};
INSTANTIATE_TEST_SUITE_P(Stall, EveryController, ::testing::Values("mpc", "lqi", "pi"));

TEST_P(EveryController, AShaftHeldAtThreeVoltsIsStopped) {
  // r = 3 V against a 5 V brake: the shaft never moves, both drives at full command. |r - y| is
  // 3 V, at the tracking limit, never above it.
  const SimulationSetup setup = LoadSimulationSetup(kRig, kEmulator);
  const Scenario sc = FromText(
      "duration: 5.0\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.2, hold: 3.0}\nbrake:\n  - {t: 0.0, hold: 5.0}\n");
  const LoopRun run = RunScenario(setup, GetParam(), sc);
  EXPECT_THAT(run.result.reason, ::testing::AnyOf(StopReason::kStall, StopReason::kTrackingError))
      << run.result.message;
  long stop_tick = -1;
  for (std::size_t i = 0; i < run.records.size(); ++i)
    if (run.records[i].supervisor_state >= static_cast<std::uint8_t>(SupervisorState::kStopping)) {
      stop_tick = static_cast<long>(i);
      break;
    }
  ASSERT_GE(stop_tick, 0);
  const double stop_t = static_cast<double>(stop_tick) * setup.plant.ts;
  EXPECT_LT(stop_t, 0.2 + setup.supervisor.stall_time + 0.5) << run.result.message;
  EXPECT_EQ(run.records.back().u1, 0.0);
}

TEST(Stall, TheCheckOnItsOwn) {
  SupervisorConfig cfg;   // 2.25 V, 0.2 V, 1.5 s
  Supervisor sup(cfg, ControlLimits{}, 0.005);
  const RigCommand full{2.5, 0.0, 0.0, true};
  for (int k = 0; k < 299; ++k) sup.CheckStall(k * 0.005, full, 0.05);
  EXPECT_FALSE(sup.stopping());
  sup.CheckStall(300 * 0.005, RigCommand{2.0, 2.0, 0.0, true}, 0.05);   // no longer full: the clock restarts
  for (int k = 301; k < 600; ++k) sup.CheckStall(k * 0.005, full, 0.05);
  EXPECT_FALSE(sup.stopping());
  for (int k = 600; k <= 601; ++k) sup.CheckStall(k * 0.005, full, 0.05);
  ASSERT_TRUE(sup.stopping());
  EXPECT_EQ(sup.reason(), StopReason::kStall);
  EXPECT_THAT(std::string(sup.detail()), HasSubstr("|u| 2.500 V >= 2.25 V with |y_hat| 0.050 V <= 0.2 V for 1.50 s"));
}

TEST(Tracking, AnErrorAtTheLimitCounts) {
  Supervisor sup(SupervisorConfig{}, ControlLimits{}, 0.005);
  for (int k = 0; k <= 300; ++k) sup.CheckTracking(k * 0.005, 3.0, 0.0);   // |r - y_hat| = 3 V exactly
  EXPECT_EQ(sup.reason(), StopReason::kTrackingError);
}

}  // namespace
}  // namespace rigmpc
