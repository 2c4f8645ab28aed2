// The delay hedge of the condensed MPC (mpc.delay_hedge_margin): the plan, applied a tick later to a
// plant that starts from the late start, keeps that plant within the margin of the reference; a
// hedge that the past has already lost solves the plain QP; the controller hedges only while a
// tick more delay is plausible. The late plant is simulated here stage by stage from the model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/mpc/condensed_mpc.hpp"

namespace rigmpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

MpcConfig ShippedConfig() {
  return ParseMpcConfig(LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml").root["mpc"]);
}

// The highest speed of a plant one tick late under `plan` from x_late: v_prev over stage 0, then
// the plan a stage late (x'_2 .. x'_N, the ones the plan moves).
double LatePeak(const CondensedMpc& mpc, Region reg, double x_late, double d, const double v_prev[2],
                const Eigen::VectorXd& plan) {
  const DiscreteScalarModel& m = mpc.model(reg);
  double x = m.Ad * x_late + m.Bd(0) * (v_prev[0] + d) + m.Bd(1) * v_prev[1];
  double peak = -std::numeric_limits<double>::infinity();
  for (int j = 0; j + 1 < mpc.horizon(); ++j) {
    x = m.Ad * x + m.Bd(0) * (plan(2 * j) + d) + m.Bd(1) * plan(2 * j + 1);
    peak = std::max(peak, x);
  }
  return peak;
}

// An approach from below at full push: the shaft at 0.4 V rising to a 1 V reference. Both plants
// (on time, a tick late) start from the same estimate.
struct Approach {
  double x0 = 0.4, d = 0.0;
  double v_prev[2] = {2.0, 1.5};
  std::vector<double> r = std::vector<double>(20, 1.0);
};

TEST(DelayHedge, ThePlanAppliedATickLateKeepsThatPlantWithinTheMargin) {
  const MpcConfig c = ShippedConfig();
  ASSERT_GT(c.delay_hedge_margin, 0.0);
  CondensedMpc mpc(ReportPlantConfig(), c);
  const Approach a;
  const Region reg = Region::kPositive;

  mpc.Reset(a.x0);
  mpc.set_late_start(kNaN);
  mpc.Solve(a.x0, a.d, a.r, a.v_prev);
  ASSERT_FALSE(mpc.hedged());
  const double plain_peak = LatePeak(mpc, reg, a.x0, a.d, a.v_prev, mpc.plan());

  mpc.Reset(a.x0);
  mpc.set_late_start(a.x0);
  const MpcStep& step = mpc.Solve(a.x0, a.d, a.r, a.v_prev);
  ASSERT_TRUE(mpc.hedged());
  ASSERT_EQ(step.qp.status, QpStatus::kSolved);
  const Eigen::VectorXd plan = mpc.plan();
  const double hedged_peak = LatePeak(mpc, reg, a.x0, a.d, a.v_prev, plan);
  std::printf("a tick late under the plan: peak %.3f V plain, %.3f V hedged (r 1 V, margin %.3f V)\n",
              plain_peak, hedged_peak, c.delay_hedge_margin);
  EXPECT_GT(plain_peak, 1.0 + 2 * c.delay_hedge_margin);  // the plain plan lands the on-time plant only
  EXPECT_LE(hedged_peak, 1.0 + c.delay_hedge_margin + 1e-6);
  // The on-time plant approaches the reference without passing it. Within the horizon it stays short
  // of it by what the late plant leads it (one more tick of the push), which only the shaft's time
  // constant takes away; the next ticks' plans see it smaller.
  const DiscreteScalarModel& m = mpc.model(reg);
  double x = a.x0, peak = a.x0;
  for (int j = 0; j < mpc.horizon(); ++j) {
    x = m.Ad * x + m.Bd(0) * (plan(2 * j) + a.d) + m.Bd(1) * plan(2 * j + 1);
    peak = std::max(peak, x);
  }
  const double lead = m.Ad * a.x0 + m.Bd(0) * (a.v_prev[0] + a.d) + m.Bd(1) * a.v_prev[1] - a.x0;
  std::printf("on time: %.3f V after the horizon (late plant's lead %.3f V)\n", x, lead);
  EXPECT_LE(peak, 1.0 + c.delay_hedge_margin);
  EXPECT_GT(x, 1.0 - lead);
}

// The hedged QP starts from the last tick's active set shifted a stage (from a hedged or a plain
// tick): the same plan as a cold solve of the same tick (to the 1e-5 V that the dense solver is held
// to against Ipopt on the closed-loop QPs; measured 2-4e-6).
TEST(DelayHedge, AWarmStartedHedgedSolveGivesTheColdPlan) {
  const MpcConfig c = ShippedConfig();
  CondensedMpc mpc(ReportPlantConfig(), c), cold(ReportPlantConfig(), c);
  Approach a;
  for (const bool first_hedged : {true, false}) {
    mpc.Reset(a.x0);
    mpc.set_late_start(first_hedged ? a.x0 : kNaN);
    mpc.Solve(a.x0, a.d, a.r, a.v_prev);
    ASSERT_EQ(mpc.hedged(), first_hedged);
    const double x1 = 0.6, v1[2] = {mpc.plan()(0), mpc.plan()(1)};
    mpc.set_late_start(x1);
    mpc.Solve(x1, a.d, a.r, v1);
    ASSERT_TRUE(mpc.hedged());
    cold.Reset(x1);
    cold.set_late_start(x1);
    cold.Solve(x1, a.d, a.r, v1);
    ASSERT_TRUE(cold.hedged());
    EXPECT_LE((mpc.plan() - cold.plan()).lpNorm<Eigen::Infinity>(), 1e-5) << "first tick hedged: " << first_hedged;
  }
}

TEST(DelayHedge, AHedgeThePastHasLostSolvesThePlainQp) {
  const MpcConfig c = ShippedConfig();
  CondensedMpc mpc(ReportPlantConfig(), c);
  Approach a;
  a.x0 = 0.9;  // a late plant already at 1.3 V passes 1 V + margin whatever the plan does
  mpc.Reset(a.x0);
  mpc.set_late_start(1.3);
  const MpcStep& hedged = mpc.Solve(a.x0, a.d, a.r, a.v_prev);
  EXPECT_FALSE(mpc.hedged());
  const double v_lost = hedged.v[0];
  mpc.Reset(a.x0);
  mpc.set_late_start(kNaN);
  EXPECT_DOUBLE_EQ(mpc.Solve(a.x0, a.d, a.r, a.v_prev).v[0], v_lost);
}

TEST(DelayHedge, OffAtAZeroMargin) {
  MpcConfig c = ShippedConfig();
  c.delay_hedge_margin = 0.0;
  CondensedMpc mpc(ReportPlantConfig(), c);
  const Approach a;
  mpc.Reset(a.x0);
  mpc.set_late_start(a.x0);
  mpc.Solve(a.x0, a.d, a.r, a.v_prev);
  EXPECT_FALSE(mpc.hedged());
  EXPECT_EQ(mpc.hedged_qp(Region::kPositive).g.size(), mpc.variables());
}

// The controller hedges while a tick more than the delay it predicts through is within three std of
// the estimator's learnt delay: at a run's start (0 +- 0.5 ticks), not once it is learnt.
TEST(DelayHedge, TheControllerHedgesWhileATickMoreDelayIsPlausible) {
  const PlantConfig plant = ReportPlantConfig();
  MpcController mpc(plant, ShippedConfig());
  std::vector<double> preview(static_cast<std::size_t>(mpc.preview_length()), 1.0);
  const auto approach = [&](double delay, double delay_std) {
    mpc.Reset(0.4);
    ControlInput in;
    in.y = in.y_hat = 0.4;
    in.r = 1.0;
    in.preview = preview;
    in.command_delay = delay;
    in.command_delay_std = delay_std;
    for (int k = 0; k < 3; ++k) mpc.Compute(in);  // a push written: the late plant is ahead
    return mpc.mpc().condensed()->hedged();
  };
  EXPECT_TRUE(approach(0.0, 0.5));    // a run's start
  EXPECT_TRUE(approach(0.5, 0.3));    // half learnt: 1 - 0.5 < 3 x 0.3
  EXPECT_FALSE(approach(0.0, 0.05));  // learnt: 1 > 3 x 0.05
  EXPECT_FALSE(approach(1.0, 0.1));   // learnt at a tick: predicted through, 2 ticks implausible
  EXPECT_FALSE(approach(0.0, kNaN));  // no estimate of its std: the delay taken as known
}

// mpc.delay_hedge_margin in rig.yaml set to `value`: the parser's error, or "(no error)".
std::string MarginError(const std::string& value) {
  std::ifstream f(RIGMPC_SOURCE_DIR "/config/rig.yaml");
  std::stringstream text;
  text << f.rdbuf();
  std::string rig = text.str();
  const std::string line = "  delay_hedge_margin: 0.025";
  const std::size_t at = rig.find(line);
  if (at == std::string::npos) return "rig.yaml has no '" + line + "'";
  rig.replace(at, line.size(), "  delay_hedge_margin: " + value);
  try {
    ParseMpcConfig(YamlNode::LoadString(rig, "rig.yaml")["mpc"]);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DelayHedge, TheMarginIsBoundedAndTheErrorNamesTheKey) {
  EXPECT_EQ(MarginError("0"), "(no error)");
  EXPECT_EQ(MarginError("0.5"), "(no error)");
  for (const char* bad : {"-0.01", "0.6", ".nan"}) {
    const std::string e = MarginError(bad);
    EXPECT_NE(e.find("rig.yaml:94:23: mpc.delay_hedge_margin: must be"), std::string::npos) << e;
    EXPECT_NE(e.find(std::string(bad) == ".nan" ? "finite" : "in [0, 0.5]"), std::string::npos) << e;
  }
  EXPECT_NE(MarginError("wide").find("expected a number"), std::string::npos);
}

}  // namespace
}  // namespace rigmpc
