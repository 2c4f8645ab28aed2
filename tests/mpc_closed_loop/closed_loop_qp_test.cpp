// The QP sequence of a closed-loop run of the requirement scenarios: every
// backend solves the very QPs the MPC met on the emulator; the dense solver agrees with Ipopt to
// 1e-6 in objective and 1e-5 in u (but where Ipopt stops inside a bound held with a multiplier near
// zero) and meets the KKT conditions to 1e-8.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rigmpc/harness/qp_sequence.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/mpc/qp_dense.hpp"
#include "rigmpc/mpc/qp_kkt.hpp"

#include <cstdio>
#include <filesystem>

namespace rigmpc {
namespace {

const std::string kDir = RIGMPC_SOURCE_DIR;

TEST(ClosedLoopQpSequence, DenseAgreesWithIpoptAndMeetsKkt) {
  const SimulationSetup setup = LoadSimulationSetup(kDir + "/config/rig.yaml", kDir + "/config/emulator.yaml");
  MpcConfig mpc = ParseMpcConfig(LoadRigConfig(kDir + "/config/rig.yaml").root["mpc"]);
  const std::vector<Scenario> scenarios = {LoadScenario(kDir + "/config/scenarios/step_m6_to_6.yaml"),
                                           LoadScenario(kDir + "/config/scenarios/brake_steps.yaml")};
  const QpSequence seq = RecordQpSequence(setup, mpc, scenarios);
  ASSERT_GT(seq.ticks.size(), 1000u);
  // The condensed MPC gives its QPs the stage layout, which the dense solver's saturation test needs.
  for (const QpData& qp : seq.problems) EXPECT_EQ(qp.stage_vars, seq.stage_vars);

  QpSettings uncapped;
  uncapped.max_iterations = 20000;
  const QpSettings ipopt_settings;
  std::vector<std::unique_ptr<QpSolver>> dense, ipopt;
  for (const QpData& qp : seq.problems) {
    dense.push_back(MakeQpSolver("dense", uncapped));
    dense.back()->Setup(qp);
    ipopt.push_back(MakeQpSolver("ipopt", ipopt_settings));
    ipopt.back()->Setup(qp);
  }
  int active_ticks = 0, compared = 0, saturated = 0;
  for (std::size_t k = 0; k < seq.ticks.size(); ++k) {
    const QpSequenceTick& t = seq.ticks[k];
    QpData qp = seq.problems[static_cast<std::size_t>(t.qp)];
    qp.g = t.g;
    qp.lb = t.lb;
    qp.ub = t.ub;
    qp.lbA = t.lbA;
    qp.ubA = t.ubA;
    QpSolver& d = *dense[static_cast<std::size_t>(t.qp)];
    d.UpdateVectors(t.g, t.lb, t.ub, t.lbA, t.ubA);
    const QpResult rd = d.Solve();
    ASSERT_EQ(rd.status, QpStatus::kSolved) << "tick " << k;
    saturated += static_cast<DenseQpSolver&>(d).last_stats().saturated;
    const QpKkt kkt = CheckKkt(qp, d.solution(), d.multipliers());
    ASSERT_LE(kkt.max(), 1e-8) << "tick " << k;
    // The closed loop's own solution (warm-started, capped) is the same optimum.
    EXPECT_NEAR(QpObjective(qp, t.z), QpObjective(qp, d.solution()), 1e-6 * (1 + std::abs(rd.objective)));
    const bool active = rd.active_constraints > 0;
    active_ticks += active;
    // Ipopt is slow (milliseconds a QP): every constrained tick, and every 25th of the others.
    if (!active && k % 25 != 0) continue;
    QpSolver& p = *ipopt[static_cast<std::size_t>(t.qp)];
    p.UpdateVectors(t.g, t.lb, t.ub, t.lbA, t.ubA);
    const QpResult rp = p.Solve();
    ASSERT_EQ(rp.status, QpStatus::kSolved) << "tick " << k;
    EXPECT_NEAR(rd.objective, rp.objective, 1e-6 * (1 + std::abs(rp.objective))) << "tick " << k;
    // At a bound the dense solver holds with a multiplier near zero, Ipopt's complementarity (slack
    // x multiplier within its tolerance) leaves it inside the bound by up to tol / multiplier.
    const Eigen::VectorXd& held = d.multipliers();
    for (Eigen::Index i = 0; i < d.solution().size(); ++i) {
      const double inside =
          held(i) != 0.0 ? std::min(10.0 * ipopt_settings.ipopt_tolerance / std::abs(held(i)), 1e-3) : 0.0;
      EXPECT_LE(std::abs(d.solution()(i) - p.solution()(i)), 1e-5 + inside) << "tick " << k << ", variable " << i;
    }
    ++compared;
  }
  EXPECT_GT(active_ticks, 20) << "the sequence must exercise the constraints";
  // Solved cold tick by tick: from rest toward -6 V every move of the horizon is at its limit, which
  // the saturation test answers (and Ipopt and the KKT check above agree with).
  EXPECT_GT(saturated, 0);
  std::printf("closed-loop QPs: %zu ticks, %d with active constraints, %d compared with Ipopt\n", seq.ticks.size(),
              active_ticks, compared);
}

TEST(ClosedLoopQpSequence, TheFileKeepsTheStageLayout) {
  // --export-qp / --qp-file: the layout is in the file once and reaches every problem read back.
  const SimulationSetup setup = LoadSimulationSetup(kDir + "/config/rig.yaml", kDir + "/config/emulator.yaml");
  MpcConfig mpc = ParseMpcConfig(LoadRigConfig(kDir + "/config/rig.yaml").root["mpc"]);
  QpSequence seq = RecordQpSequence(setup, mpc, {LoadScenario(kDir + "/config/scenarios/step_m6_to_6.yaml")});
  seq.ticks.resize(20);
  const std::string path = (std::filesystem::temp_directory_path() / "rigmpc_layout_test.json").string();
  WriteQpSequence(seq, path);
  const QpSequence back = ReadQpSequence(path);
  std::remove(path.c_str());
  ASSERT_EQ(back.problems.size(), seq.problems.size());
  EXPECT_EQ(back.stage_vars, 2);
  for (const QpData& qp : back.problems) EXPECT_EQ(qp.stage_vars, back.stage_vars);
}

}  // namespace
}  // namespace rigmpc
