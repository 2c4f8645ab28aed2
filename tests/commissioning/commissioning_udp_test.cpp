// The commissioning chain end to end over UDP, as a user runs it against a rig never seen before:
// `rigmpc emulate` serves config/plants/perturbed.yaml (gains, time constants, dead zones and friction
// off the report's), then `rigmpc check` passes, `rigmpc identify --plant udp:...` recovers that
// plant's models, and `rigmpc run --config` with the config it wrote meets R1 on it.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/identify_experiment.hpp"
#include "rigmpc_process.hpp"

namespace rigmpc::test {
namespace {

using namespace std::chrono_literals;

const std::string kPerturbed = kSource + "/config/plants/perturbed.yaml";

// The shaft's steady-state balance with one drive at command u (emulator.hpp):
//   0 = -w - drag w|w| + e(u, w) - sign(w) coulomb.
double Balance(const RigEmulator& emu, int motor, double u, double w) {
  const EmulatorConfig& c = emu.config();
  const double coulomb = (w > 0 ? 1 : -1) * c.coulomb_effort;
  return -w - c.quadratic_drag * w * std::abs(w) + emu.DriveEffort(motor - 1, u, w) - coulomb;
}

// The steady speed from motion at command u (bisection on the balance, which falls with w).
double SteadySpeed(const RigEmulator& emu, int motor, double u) {
  double lo = u > 0 ? 1e-9 : -7.0, hi = u > 0 ? 7.0 : -1e-9;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (Balance(emu, motor, u, mid) > 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// What the file's physics says a step experiment measures: the operating speed, the static gain
// across the step and the time constant of the linearization halfway through it.
FirstOrderModel PhysicsModel(const EmulatorConfig& cfg, const StepExperiment& e) {
  const RigEmulator emu(cfg, 0.005);
  const double w0 = SteadySpeed(emu, e.motor, e.u0()), w1 = SteadySpeed(emu, e.motor, e.u1());
  const double w = 0.5 * (w0 + w1), h = 1e-5;
  const double slope = (Balance(emu, e.motor, e.u1(), w + h) - Balance(emu, e.motor, e.u1(), w - h)) / (2 * h);
  FirstOrderModel m;
  m.name = e.name();
  m.op_command = e.u0();
  m.op_speed = w0;
  m.A0 = (w1 - w0) / (e.u1() - e.u0());
  m.tau = (w > 0 ? cfg.tau_positive : cfg.tau_negative) / -slope;
  return m;
}

const nlohmann::json& ModelNamed(const nlohmann::json& j, const std::string& name) {
  for (const nlohmann::json& m : j["models"])
    if (m["name"] == name) return m;
  throw std::runtime_error("no model " + name);
}

TEST(CommissioningOverUdp, CheckIdentifyAndRunOnAPerturbedPlant) {
  if (!std::filesystem::exists(RigmpcBinary())) GTEST_SKIP() << "no " << RigmpcBinary();
  const std::string dir = ::testing::TempDir() + "/commissioning_udp";
  std::filesystem::create_directories(dir);
  const Ports p;
  EmulatorProcess emu({"--plant", p.rig_spec(), "--clock", "lockstep", "--config", kPerturbed, "--rig-config",
                       kSource + "/config/rig.yaml", "--idle-exit", "15"});
  ASSERT_TRUE(emu.WaitUntilListening()) << "rigmpc emulate did not start";
  const std::vector<std::string> link = {"--plant", p.controller_spec(), "--clock", "lockstep"};
  auto with = [&](std::vector<std::string> args) {
    args.insert(args.end(), link.begin(), link.end());
    return RunRigmpc(args);
  };
  const auto t0 = std::chrono::steady_clock::now();

  // 1. Bring-up.
  const ProcessResult check = with({"check", "--config", kSource + "/config/rig.yaml"});
  EXPECT_EQ(check.status, 0) << check.output;
  EXPECT_NE(check.output.find("check: 10 of 10 passed"), std::string::npos) << check.output;

  // 2. Identification over UDP, and the config it writes.
  const std::string rig = dir + "/rig_perturbed.yaml";
  const ProcessResult ident = with({"identify", "--experiment", "step", "--config", kSource + "/config/rig.yaml",
                                    "--json", dir + "/identify.json", "--write", rig, "--out", dir + "/logs"});
  ASSERT_EQ(ident.status, 0) << ident.output;
  EXPECT_NE(ident.output.find("rigmpc: config " + kSource + "/config/rig.yaml (--config)"), std::string::npos);
  const nlohmann::json udp = ReadJson(dir + "/identify.json");

  // The same experiments in process on the same file: the reference implementation of the experiment.
  const ProcessResult local = RunRigmpc({"identify", "--plant", "emulator", "--emulator-config", kPerturbed,
                                         "--config", kSource + "/config/rig.yaml", "--json", dir + "/local.json",
                                         "--out", dir + "/local_logs"});
  ASSERT_EQ(local.status, 0) << local.output;
  const nlohmann::json in_process = ReadJson(dir + "/local.json");

  const EmulatorConfig perturbed = LoadEmulatorConfig(kPerturbed);
  const PlantConfig report = ReportPlantConfig();
  int off_the_report = 0;
  for (const StepExperiment& e : ReportStepExperiments()) {
    SCOPED_TRACE(e.name());
    const nlohmann::json& got = ModelNamed(udp, e.name());
    const FirstOrderModel truth = PhysicsModel(perturbed, e);
    const double A0 = got["A0"], tau = got["tau"], op = got["op_speed"];
    std::printf("%s over UDP: A0 %.3f (physics %.3f, %+.1f %%), tau %.4f (%.4f, %+.1f %%), op %.4f (%.4f, %+.4f V)\n",
                e.name().c_str(), A0, truth.A0, 100 * (A0 / truth.A0 - 1), tau, truth.tau, 100 * (tau / truth.tau - 1),
                op, truth.op_speed, op - truth.op_speed);
    EXPECT_NEAR(A0, truth.A0, 0.03 * truth.A0);
    EXPECT_NEAR(tau, truth.tau, 0.03 * truth.tau);
    const nlohmann::json& ref = ModelNamed(in_process, e.name());
    EXPECT_NEAR(A0, ref["A0"].get<double>(), 0.03 * ref["A0"].get<double>());
    EXPECT_NEAR(tau, ref["tau"].get<double>(), 0.03 * ref["tau"].get<double>());
    EXPECT_NEAR(op, ref["op_speed"].get<double>(), 0.02);
    // The experiment holds the operating point 12 s after the saturated push: on the slow backward
    // direction (tau 2.1 s) e^(-12 / tau) of that transient, 0.02 - 0.03 V, is still in the speed.
    EXPECT_NEAR(op, truth.op_speed, 0.04);
    const MotorConfig& m = report.motors[static_cast<std::size_t>(e.motor - 1)];
    const FirstOrderModel& configured = e.direction > 0 ? m.positive : m.negative;
    off_the_report += std::abs(A0 / configured.A0 - 1) > 0.05;
  }
  EXPECT_GE(off_the_report, 3) << "the perturbed plant should not look like the report's";

  // 3. The MPC with the written config on the same plant: R1 (< 0.5 s) on every full-range step.
  const ProcessResult run = with({"run", "--config", rig, "--scenario", "steps_large", "--json", dir + "/run.json",
                                  "--quiet"});
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json steps = ReadJson(dir + "/run.json")["metrics"]["steps"];
  ASSERT_EQ(steps.size(), 4u) << run.output;
  for (const nlohmann::json& s : steps) {
    SCOPED_TRACE(s.dump());
    ASSERT_TRUE(s["settling_s"].is_number());
    EXPECT_LT(s["settling_s"].get<double>(), 0.5);
  }
  std::printf("check, identify (5 experiments) and run over UDP: %.1f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

// The rig vanishes in the middle of an experiment: the supervisor's safe stop, exit 1, and the log so far.
// One identification over UDP whose rig is killed `after` the emulator started.
ProcessResult IdentifyWithTheRigKilledAfter(const std::string& dir, std::chrono::milliseconds after) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const Ports p;
  EmulatorProcess emu({"--plant", p.rig_spec(), "--clock", "lockstep", "--config", kSource + "/config/emulator.yaml",
                       "--rig-config", kSource + "/config/rig.yaml", "--idle-exit", "10"},
                      dir + "/emulate.err");
  EXPECT_TRUE(emu.WaitUntilListening()) << "rigmpc emulate did not start";
  std::thread killer([&] {
    std::this_thread::sleep_for(after);
    emu.Kill(SIGKILL);
  });
  ProcessResult r = RunRigmpc({"identify", "--plant", p.controller_spec(), "--clock", "lockstep", "--experiment", "step",
                               "--config", kSource + "/config/rig.yaml", "--out", dir});
  killer.join();
  return r;
}

TEST(IdentifyOverUdp, TheRigGoneMidExperimentIsASafeStop) {
  if (!std::filesystem::exists(RigmpcBinary())) GTEST_SKIP() << "no " << RigmpcBinary();
  // An experiment (29 s of ticks) takes about 0.4 s; a slow start (a sanitizer build, a loaded
  // machine) or the gap between two experiments can take a kill instead: then it is tried later.
  ProcessResult r;
  for (const auto after : {300ms, 500ms, 700ms, 900ms, 1200ms}) {
    r = IdentifyWithTheRigKilledAfter(::testing::TempDir() + "/identify_rig_gone", after);
    if (r.output.find("runtime fault: step_G") != std::string::npos) break;
  }
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("runtime fault: step_G"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("safe stop at t = "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("measurement lost"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace rigmpc::test
