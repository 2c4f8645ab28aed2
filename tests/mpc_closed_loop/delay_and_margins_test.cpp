// A command delay that the config states is predicted through; the margins that `rigmpc design`
// reports are the ones the loop has (control/loop_margins.hpp, control/mpc_controller.hpp).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <deque>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/loop_margins.hpp"
#include "rigmpc/control/metrics.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {
namespace {

const std::string kDir = RIGMPC_SOURCE_DIR;

struct DelayedRun {
  RunMetrics metrics;
  int predicted_through{};  // the delay the MPC predicted through at the end [ticks]
};

// `learn`: the estimator learns the delay that is not stated (the shipped config); else it takes
// plant.command_delay_ticks as the whole delay.
DelayedRun RunOnDelayedEmulator(int plant_delay, int stated_delay, const std::string& scenario, bool learn = true) {
  const RigConfigFile rig = LoadRigConfig(
      kDir + "/config/rig.yaml", {{"plant.command_delay_ticks", std::to_string(stated_delay)},
                                  {"estimator.command_delay_std", learn ? "0.5" : "0"}});
  SimulationSetup setup = LoadSimulationSetup(rig, kDir + "/config/emulator.yaml");
  setup.emulator.command_delay_ticks = plant_delay;
  MpcController mpc(setup.plant, ParseMpcConfig(rig.root["mpc"]));
  EXPECT_EQ(mpc.preview_length(), 20 + stated_delay + kMaxUnstatedDelayTicks);
  const Scenario s = LoadScenario(kDir + "/config/scenarios/" + scenario);
  const SimulationRun run = Simulate(mpc, setup, s);
  EXPECT_EQ(run.loop.reason, StopReason::kScenarioEnd) << run.loop.message;
  MetricsOptions mo;
  mo.ts = setup.plant.ts;
  return {ComputeMetrics(run.records, s, mo), mpc.delay()};
}

double WorstOvershootV(const RunMetrics& m) {
  double worst = 0.0;
  for (const StepMetric& s : m.steps) worst = std::max(worst, s.overshoot_pct / 100.0 * std::abs(s.to - s.from));
  return worst;
}

double WorstSettling(const RunMetrics& m) {
  double worst = 0.0;
  for (const StepMetric& s : m.steps) worst = std::max(worst, std::isfinite(s.settling_s) ? s.settling_s : 99.0);
  return worst;
}

TEST(StatedDelay, TwoTicksPredictedThroughMeetTheSettlingAndNoiseBounds) {
  const DelayedRun stated_run = RunOnDelayedEmulator(2, 2, "steps_small.yaml");
  EXPECT_EQ(stated_run.predicted_through, 2);  // a right statement is not learnt down
  const RunMetrics& stated = stated_run.metrics;
  const RunMetrics unstated = RunOnDelayedEmulator(2, 0, "steps_small.yaml", false).metrics;
  std::printf("2 ticks of delay on steps_small: settling %.3f s, rms %.4f V stated; %.3f s, %.4f V unstated\n",
              WorstSettling(stated), stated.rms_error_steady, WorstSettling(unstated), unstated.rms_error_steady);
  EXPECT_LT(WorstSettling(stated), 0.5);
  EXPECT_LT(stated.rms_error_steady, 1.5 * 0.01);
  EXPECT_LT(WorstSettling(stated), 0.5 * WorstSettling(unstated));   // predicted through, not only tolerated
}

TEST(UnstatedDelay, IsLearntAndPredictedThrough) {
  for (int plant_delay : {1, 2}) {
    const DelayedRun learnt = RunOnDelayedEmulator(plant_delay, 0, "steps_small.yaml");
    const DelayedRun fixed = RunOnDelayedEmulator(plant_delay, 0, "steps_small.yaml", false);
    std::printf("%d ticks late, not stated: predicted through %d; settling %.3f s, overshoot %.4f V, rms %.4f V "
                "(not learnt: %.3f s, %.4f V, %.4f V)\n",
                plant_delay, learnt.predicted_through, WorstSettling(learnt.metrics), WorstOvershootV(learnt.metrics),
                learnt.metrics.rms_error_steady, WorstSettling(fixed.metrics), WorstOvershootV(fixed.metrics),
                fixed.metrics.rms_error_steady);
    EXPECT_EQ(learnt.predicted_through, plant_delay);
    EXPECT_LT(WorstSettling(learnt.metrics), 0.5);
    EXPECT_LT(learnt.metrics.rms_error_steady, 1.5 * 0.01);
    // The worst overshoot is the first step's, from rest, before a command change has taught the
    // delay (a shaft held by stiction teaches none): measured 0.024 against 0.045 V at one tick,
    // 0.134 against 0.164 V at two. What the learnt delay buys at two ticks is the settling of the
    // steps after it: 0.070 against 0.195 s.
    EXPECT_LT(WorstOvershootV(learnt.metrics), (plant_delay == 1 ? 0.75 : 1.0) * WorstOvershootV(fixed.metrics));
    if (plant_delay == 2) {
      EXPECT_LT(WorstSettling(learnt.metrics), 0.5 * WorstSettling(fixed.metrics));
    }
  }
}

TEST(StatedDelay, AnOverstatedDelayIsLearntBackDown) {
  // Two ticks stated, none on the plant: the estimator learns the delay's error both ways, and the
  // loop ends predicting through none, as good as the right statement. Learnt only upwards, the
  // error would run the other way (3.6 ticks at the end, TV(u) 30.6 against 10.5 V/s).
  const DelayedRun over = RunOnDelayedEmulator(0, 2, "steps_small.yaml");
  const DelayedRun right = RunOnDelayedEmulator(0, 0, "steps_small.yaml");
  EXPECT_EQ(over.predicted_through, 0);
  EXPECT_LT(over.metrics.u_tv_per_s, 1.2 * right.metrics.u_tv_per_s);
  EXPECT_LT(over.metrics.rms_error_steady, 1.2 * right.metrics.rms_error_steady);
  EXPECT_LT(WorstSettling(over.metrics), 0.5);
}

TEST(UnstatedDelay, BrakesAndSinesOnAnUndelayedPlantAreNotDelay) {
  for (const char* scenario : {"brake_steps.yaml", "sine_4hz_pos3.yaml", "steps_large.yaml"}) {
    const DelayedRun run = RunOnDelayedEmulator(0, 0, scenario);
    EXPECT_EQ(run.predicted_through, 0) << scenario;
    // ... nor, on a plant whose two ticks are stated, less delay.
    EXPECT_EQ(RunOnDelayedEmulator(2, 2, scenario).predicted_through, 2) << scenario;
  }
}

TEST(StatedDelay, NoDelayStatedIsTheUndelayedController) {
  const RunMetrics a = RunOnDelayedEmulator(0, 0, "sine_4hz_pos3.yaml").metrics;
  ASSERT_EQ(a.sines.size(), 1u);
  EXPECT_LT(std::abs(a.sines[0].gain_db), 1.0);
  EXPECT_LT(std::abs(a.sines[0].phase_deg), 10.0);
}

TEST(LoopMargins, TheShippedTuningMeetsTheClassicalTargets) {
  const RigConfigFile rig = LoadRigConfig(kDir + "/config/rig.yaml");
  EstimatorConfig est = ParseEstimatorConfig(rig.root["estimator"]);
  est.friction_model = true;
  const MpcConfig mpc = ParseMpcConfig(rig.root["mpc"]);
  for (double r0 : {3.0, -3.0}) {
    const LoopMargins m = MpcLoopMargins(rig.plant, est, mpc, r0);
    std::printf("at %+.0f V: gain margin %.1f dB, phase margin %.1f deg at %.2f Hz, delay margin %.2f ticks\n", r0,
                m.gain_margin_db, m.phase_margin_deg, m.crossover_hz, m.delay_margin_ticks);
    EXPECT_GE(m.gain_margin_db, 6.0);
    EXPECT_GE(m.phase_margin_deg, 35.0);
    EXPECT_GE(m.delay_margin_ticks, 1.5);
  }
}

// The loop of the MPC and its estimator on the linear model itself with `extra` ticks of delay the
// controller does not know: the largest |y - r| over the last 0.5 s after a 0.05 V offset at 3 V.
// With `on_tachometer` the MPC gets the speed itself and d = 0 (EstimateSource::kTachometer).
double ResidualOscillation(int extra, bool on_tachometer = false) {
  const RigConfigFile rig = LoadRigConfig(kDir + "/config/rig.yaml");
  EstimatorConfig ec = ParseEstimatorConfig(rig.root["estimator"]);
  ec.friction_model = true;
  MpcController mpc(rig.plant, ParseMpcConfig(rig.root["mpc"]));
  SpeedEstimator est(rig.plant, ec);
  FrictionModel friction(rig.plant, ec.friction_smoothing);
  const DiscreteScalarModel m = Discretize(CombinedModel(rig.plant, Region::kPositive), rig.plant.ts);
  double w = 3.05;
  est.Reset(3.0);
  mpc.Reset(3.0);
  std::deque<std::array<double, 2>> line(static_cast<std::size_t>(extra), {0.0, 0.0});
  std::vector<double> preview(static_cast<std::size_t>(mpc.preview_length()), 3.0);
  double u[2]{0.0, 0.0}, worst = 0.0;
  // The plant's effective commands through the friction map the controller inverts: only the delay differs.
  for (int k = 0; k < 600; ++k) {
    est.Update(w, true, u[0], u[1]);
    ControlInput in;
    in.y = w;
    in.y_hat = on_tachometer ? w : est.speed();
    in.d_hat = on_tachometer ? 0.0 : est.disturbance();
    in.r = 3.0;
    in.preview = preview;
    const ControlOutput out = mpc.Compute(in);
    u[0] = out.u[0];
    u[1] = out.u[1];
    line.push_back({friction.Effective(0, u[0]), friction.Effective(1, u[1])});
    const auto v = line.front();
    line.pop_front();
    w = m.Ad * w + m.Bd(0) * v[0] + m.Bd(1) * v[1];
    if (k >= 500) worst = std::max(worst, std::abs(w - 3.0));
  }
  return worst;
}

TEST(LoopMargins, TheDelayMarginIsWhereTheLinearLoopStopsSettling) {
  const RigConfigFile rig = LoadRigConfig(kDir + "/config/rig.yaml");
  EstimatorConfig est = ParseEstimatorConfig(rig.root["estimator"]);
  est.friction_model = true;
  const double margin = MpcLoopMargins(rig.plant, est, ParseMpcConfig(rig.root["mpc"]), 3.0).delay_margin_ticks;
  const int inside = static_cast<int>(std::floor(margin)) - 1, outside = static_cast<int>(std::ceil(margin)) + 1;
  const double settled = ResidualOscillation(inside), oscillating = ResidualOscillation(outside);
  std::printf("delay margin %.2f ticks: residual %.4f V with %d extra ticks, %.4f V with %d\n", margin, settled, inside,
              oscillating, outside);
  EXPECT_LT(settled, 0.005);
  EXPECT_GT(oscillating, 0.02);
}

// On the ticks where the speed estimate follows the tachometer (a first approach) the loop runs at
// the MPC's own bandwidth: 20 Hz instead of 8, 1.9 ticks of delay margin instead of 3.8. The frequency
// response says a tick the config does not state is inside it and two are not; the loop on the
// linear model agrees.
TEST(LoopMargins, OnTheTachometerOneTickMoreSettlesAndTwoDoNot) {
  const RigConfigFile rig = LoadRigConfig(kDir + "/config/rig.yaml");
  EstimatorConfig est = ParseEstimatorConfig(rig.root["estimator"]);
  est.friction_model = true;
  const MpcConfig mpc = ParseMpcConfig(rig.root["mpc"]);
  const LoopMargins kalman = MpcLoopMargins(rig.plant, est, mpc, 3.0);
  const LoopMargins direct = MpcLoopMargins(rig.plant, est, mpc, 3.0, EstimateSource::kTachometer);
  const double one = ResidualOscillation(1, true), two = ResidualOscillation(2, true);
  std::printf("on the tachometer: phase margin %.1f deg at %.2f Hz, delay margin %.2f ticks (Kalman: %.2f ticks at "
              "%.2f Hz); residual %.4f V with 1 extra tick, %.4f V with 2\n",
              direct.phase_margin_deg, direct.crossover_hz, direct.delay_margin_ticks, kalman.delay_margin_ticks,
              kalman.crossover_hz, one, two);
  EXPECT_GT(direct.crossover_hz, 2.0 * kalman.crossover_hz);
  EXPECT_LT(direct.delay_margin_ticks, kalman.delay_margin_ticks);
  EXPECT_GT(direct.delay_margin_ticks, 1.0);
  EXPECT_LT(direct.delay_margin_ticks, 2.0);
  EXPECT_LT(one, 0.005);
  EXPECT_GT(two, 0.02);
}

}  // namespace
}  // namespace rigmpc
