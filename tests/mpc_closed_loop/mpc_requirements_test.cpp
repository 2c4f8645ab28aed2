// The MPC on the emulator against the rig's requirements (R1-R5, docs/design.md "Requirements"),
// on the requirement scenarios of config/scenarios/, with the metrics of docs/design.md; each one
// for both forms of the MPC: the shipped condensed one (backend dense) and the sparse one
// (mpc.formulation: sparse, SparseMpc; docs/sparse.md), with the same bounds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/metrics.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/control/time_optimal.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {
namespace {

const std::string kDir = RIGMPC_SOURCE_DIR;

struct Fixture {
  RigConfigFile rig = LoadRigConfig(kDir + "/config/rig.yaml");
  SimulationSetup setup = LoadSimulationSetup(kDir + "/config/rig.yaml", kDir + "/config/emulator.yaml");
  MetricsOptions options() const {
    MetricsOptions mo;
    mo.ts = setup.plant.ts;
    mo.step_bound = MakeTimeOptimalBound(setup.emulator, setup.plant);
    return mo;
  }
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

RunMetrics RunScenario(Controller& c, const std::string& scenario_file) {
  const Scenario s = LoadScenario(kDir + "/config/scenarios/" + scenario_file);
  const SimulationRun run = Simulate(c, F().setup, s);
  EXPECT_EQ(run.loop.reason, StopReason::kScenarioEnd) << scenario_file << ": " << run.loop.message;
  return ComputeMetrics(run.records, s, F().options());
}

RunMetrics RunMpc(const std::string& scenario_file, MpcConfig cfg) {
  MpcController c(F().setup.plant, cfg);
  EXPECT_EQ(c.mpc().is_sparse(), cfg.formulation == MpcFormulation::kSparse);
  return RunScenario(c, scenario_file);
}

// The shipped settings in the given form ("dense": CondensedMpc on the dense solver, "sparse":
// SparseMpc).
MpcConfig ShippedMpc(const std::string& backend) {
  MpcConfig c = ParseMpcConfig(F().rig.root["mpc"]);
  c.backend = backend;
  if (backend == "sparse") c.formulation = MpcFormulation::kSparse;
  return c;
}

const auto kBackends = ::testing::Values(std::string("dense"), std::string("sparse"));
std::string BackendName(const ::testing::TestParamInfo<std::string>& p) { return p.param; }

class MpcSteps : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(MpcSteps, SettleWithinHalfASecondNearTheTimeOptimalBoundWithoutOvershoot) {
  const auto& [file, backend] = GetParam();
  const RunMetrics m = RunMpc(file, ShippedMpc(backend));
  ASSERT_FALSE(m.steps.empty());
  for (const StepMetric& s : m.steps) {
    SCOPED_TRACE(file + " (" + backend + "): step at t = " + std::to_string(s.t) + " from " + std::to_string(s.from) +
                 " to " + std::to_string(s.to));
    ASSERT_FALSE(std::isnan(s.settling_s)) << "did not settle";
    EXPECT_LT(s.settling_s, 0.5);
    if (!std::isnan(s.bound_s) && s.bound_s > 0.05) {
      EXPECT_LE(s.settling_ratio, 1.3) << "bound " << s.bound_s;
    }
    // 2 % of a 0.5 V step is 0.01 V, the tachometer's noise: small steps get the noise floor,
    // 0.025 V (five standard deviations of the smoothed measurement, 0.0045 V).
    EXPECT_LE(s.overshoot_pct, std::max(2.0, 100.0 * 0.025 / std::abs(s.to - s.from)));
  }
}

INSTANTIATE_TEST_SUITE_P(
    RequirementScenarios, MpcSteps,
    ::testing::Combine(::testing::Values("steps_large.yaml", "steps_small.yaml", "steps_from_rest.yaml"), kBackends),
    [](const ::testing::TestParamInfo<std::tuple<std::string, std::string>>& p) {
      const std::string& file = std::get<0>(p.param);
      return file.substr(0, file.find('.')) + "_" + std::get<1>(p.param);
    });

class MpcSine : public ::testing::TestWithParam<std::string> {};
class MpcBrake : public ::testing::TestWithParam<std::string> {};
class MpcMotor2 : public ::testing::TestWithParam<std::string> {};

TEST_P(MpcSine, FourHertzWithinOneDecibelAndTenDegrees) {
  for (const char* file : {"sine_4hz_pos3.yaml", "sine_4hz_neg3.yaml"}) {
    const RunMetrics m = RunMpc(file, ShippedMpc(GetParam()));
    ASSERT_EQ(m.sines.size(), 1u) << file;
    EXPECT_LE(std::abs(m.sines[0].gain_db), 1.0) << file;
    EXPECT_LE(std::abs(m.sines[0].phase_deg), 10.0) << file;
  }
}

TEST_P(MpcSine, ThroughTheStictionIsMeasured) {
  const RunMetrics m = RunMpc("sine_4hz_zero.yaml", ShippedMpc(GetParam()));
  ASSERT_EQ(m.sines.size(), 1u);
  ASSERT_TRUE(std::isfinite(m.sines[0].gain_db));
  RecordProperty("gain_db_around_0", std::to_string(m.sines[0].gain_db));
  RecordProperty("phase_deg_around_0", std::to_string(m.sines[0].phase_deg));
  std::printf("4 Hz around 0 V (through the stiction, %s): %.2f dB, %.1f deg\n", GetParam().c_str(),
              m.sines[0].gain_db, m.sines[0].phase_deg);
  // Stated, not required: it must at least follow the sine in kind.
  EXPECT_GT(m.sines[0].gain_db, -6.0);
}

TEST_P(MpcBrake, StepRecoveryWithinFifteenHundredthsOfASecond) {
  const RunMetrics m = RunMpc("brake_steps.yaml", ShippedMpc(GetParam()));
  ASSERT_FALSE(m.brakes.empty());
  for (const BrakeMetric& b : m.brakes) {
    SCOPED_TRACE("brake at t = " + std::to_string(b.t));
    ASSERT_FALSE(std::isnan(b.recovery_s));
    EXPECT_LE(b.recovery_s, 0.15);
  }
}

TEST_P(MpcMotor2, SteadyShareBelowOnePercentQuadraticAndZeroWithL1) {
  for (const char* file : {"brake_steps.yaml", "steps_small.yaml"}) {
    const RunMetrics quad = RunMpc(file, ShippedMpc(GetParam()));
    EXPECT_LE(quad.motor2_share_steady, 0.01) << file;
    MpcConfig l1 = ShippedMpc(GetParam());
    l1.motor2_penalty = Motor2Penalty::kL1;
    const RunMetrics m1 = RunMpc(file, l1);
    EXPECT_EQ(m1.motor2_share_steady, 0.0) << file;
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, MpcSine, kBackends, BackendName);
INSTANTIATE_TEST_SUITE_P(Backends, MpcBrake, kBackends, BackendName);
INSTANTIATE_TEST_SUITE_P(Backends, MpcMotor2, kBackends, BackendName);

// The README's claim, with margins: the MPC beats the report's PI and LQI.
TEST(MpcVersusBaselines, BeatsPiAndLqiWhereTheRequirementsSay) {
  std::map<std::string, std::map<std::string, RunMetrics>> m;
  for (const char* name : {"mpc", "pi", "lqi"}) {
    for (const char* file : {"brake_steps.yaml", "sine_4hz_pos3.yaml", "steps_small.yaml"}) {
      std::unique_ptr<Controller> c = MakeController(name, F().rig);
      m[name][file] = RunScenario(*c, file);
    }
  }
  // R3: the MPC recovers from every brake step faster than PI.
  const auto& mb = m["mpc"]["brake_steps.yaml"].brakes;
  const auto& pb = m["pi"]["brake_steps.yaml"].brakes;
  ASSERT_EQ(mb.size(), pb.size());
  double mpc_worst = 0, pi_worst = 0;
  for (std::size_t i = 0; i < mb.size(); ++i) {
    mpc_worst = std::max(mpc_worst, mb[i].recovery_s);
    pi_worst = std::max(pi_worst, std::isnan(pb[i].recovery_s) ? 1e9 : pb[i].recovery_s);
  }
  EXPECT_LT(2.0 * mpc_worst, pi_worst);
  // R3 against the LQI: no brake step recovers slower or peaks higher than the LQI's worst (the
  // step detector moves d at once); the median peak is the LQI's, within the tachometer's noise.
  const auto& lb = m["lqi"]["brake_steps.yaml"].brakes;
  ASSERT_EQ(mb.size(), lb.size());
  double lqi_worst = 0, lqi_peak = 0;
  std::vector<double> mpc_peaks, lqi_peaks;
  for (std::size_t i = 0; i < mb.size(); ++i) {
    lqi_worst = std::max(lqi_worst, lb[i].recovery_s);
    lqi_peak = std::max(lqi_peak, lb[i].peak_dev);
    mpc_peaks.push_back(mb[i].peak_dev);
    lqi_peaks.push_back(lb[i].peak_dev);
  }
  std::sort(mpc_peaks.begin(), mpc_peaks.end());
  std::sort(lqi_peaks.begin(), lqi_peaks.end());
  std::printf("brake steps: worst recovery %.3f s (LQI %.3f s), median peak %.3f V (LQI %.3f V)\n", mpc_worst,
              lqi_worst, mpc_peaks[mpc_peaks.size() / 2], lqi_peaks[lqi_peaks.size() / 2]);
  EXPECT_LE(mpc_worst, lqi_worst);
  for (double p : mpc_peaks) EXPECT_LT(p, lqi_peak);
  EXPECT_LT(mpc_peaks[mpc_peaks.size() / 2], lqi_peaks[lqi_peaks.size() / 2] + 0.01);
  // 4 Hz: the MPC within 1 dB and 10 deg where LQI is not.
  const SineMetric& lqi = m["lqi"]["sine_4hz_pos3.yaml"].sines.at(0);
  EXPECT_TRUE(std::abs(lqi.gain_db) > 1.0 || std::abs(lqi.phase_deg) > 10.0);
  // R5 and R2: less motor 2 in steady windows, smoother commands than PI.
  EXPECT_LE(m["mpc"]["steps_small.yaml"].motor2_share_steady, m["lqi"]["steps_small.yaml"].motor2_share_steady);
  EXPECT_LT(m["mpc"]["steps_small.yaml"].u_tv_per_s, m["pi"]["steps_small.yaml"].u_tv_per_s);
}

}  // namespace
}  // namespace rigmpc
