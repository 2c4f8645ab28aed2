// The delay hedge of the condensed MPC (mpc.delay_hedge_margin): the plan, applied a tick later to a
// plant that starts from the late start, keeps that plant within the margin of the reference where
// the preview lands, and a late plant already past the margin where it is; a preview without a
// landing (a sine) solves the plain QP; the controller hedges only while a tick more delay is
// plausible. The late plant is simulated here stage by stage from the model.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/mpc/condensed_mpc.hpp"
#include "mpc_config_error.hpp"

namespace rigmpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

MpcConfig ShippedConfig() {
  return ParseMpcConfig(LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml").root["mpc"]);
}

// The speed after one tick of `model` under commands v from x (d on motor 1).
double Next(const DiscreteScalarModel& m, double x, double d, double v1, double v2) {
  return m.Ad * x + m.Bd(0) * (v1 + d) + m.Bd(1) * v2;
}

// The extreme speed (the highest with up > 0, else the lowest) of a plant one tick late under
// `plan` from its stage-1 speed x1: the plan a stage late (x'_2 .. x'_N, the ones the plan moves).
double LateExtreme(const CondensedMpc& mpc, Region reg, double x1, double d, const Eigen::VectorXd& plan, double up) {
  const DiscreteScalarModel& m = mpc.model(reg);
  double x = x1, extreme = up * -std::numeric_limits<double>::infinity();
  for (int j = 0; j + 1 < mpc.horizon(); ++j) {
    x = Next(m, x, d, plan(2 * j), plan(2 * j + 1));
    extreme = up > 0 ? std::max(extreme, x) : std::min(extreme, x);
  }
  return extreme;
}

// An approach at full push: the shaft at x0 on its way to r (0.4 -> 1 V from below; -1.4 -> -1 V
// from above, in the negative region and braking). The late plant has had the push a tick longer.
struct Approach {
  double x0 = 0.4, d = 0.0, r_to = 1.0;
  double v_prev[2] = {2.0, 1.5};
  double Late(const CondensedMpc& mpc) const {
    return Next(mpc.model(RegionOf(x0)), x0, d, v_prev[0], v_prev[1]);
  }
  std::vector<double> r() const { return std::vector<double>(20, r_to); }
};

Approach FromAbove() {
  Approach a;
  a.x0 = -1.4;
  a.r_to = -1.0;
  a.v_prev[0] = 2.0;  // braking the negative speed
  a.v_prev[1] = 1.5;
  return a;
}

class DelayHedgeSide : public ::testing::TestWithParam<bool> {};

TEST_P(DelayHedgeSide, ThePlanAppliedATickLateKeepsThatPlantWithinTheMargin) {
  const MpcConfig c = ShippedConfig();
  ASSERT_GT(c.delay_hedge_margin, 0.0);
  CondensedMpc mpc(ReportPlantConfig(), c);
  const Approach a = GetParam() ? Approach{} : FromAbove();
  const double up = a.r_to > a.x0 ? 1.0 : -1.0;
  const Region reg = RegionOf(a.x0);
  const double x1 = a.Late(mpc);

  mpc.Reset(a.x0);
  mpc.set_late_start(kNaN);
  mpc.Solve(a.x0, a.d, a.r(), a.v_prev);
  ASSERT_FALSE(mpc.hedged());
  ASSERT_EQ(mpc.region(), reg);
  const double plain = LateExtreme(mpc, reg, x1, a.d, mpc.plan(), up);

  mpc.Reset(a.x0);
  mpc.set_late_start(x1);
  const MpcStep& step = mpc.Solve(a.x0, a.d, a.r(), a.v_prev);
  ASSERT_TRUE(mpc.hedged());
  ASSERT_EQ(step.qp.status, QpStatus::kSolved);
  const Eigen::VectorXd plan = mpc.plan();
  const double hedged = LateExtreme(mpc, reg, x1, a.d, plan, up);
  std::printf("%.1f -> %.1f V, a tick late under the plan: %.3f V plain, %.3f V hedged (margin %.3f V)\n", a.x0,
              a.r_to, plain, hedged, c.delay_hedge_margin);
  EXPECT_GT(up * (plain - a.r_to), 2 * c.delay_hedge_margin);  // the plain plan lands the on-time plant only
  EXPECT_LE(up * (hedged - a.r_to), c.delay_hedge_margin + 1e-6);
  // The on-time plant approaches the reference without passing it. Within the horizon it stays short
  // of it by what the late plant leads it (one more tick of the push), which only the shaft's time
  // constant takes away; the next ticks' plans see it smaller.
  const DiscreteScalarModel& m = mpc.model(reg);
  double x = a.x0, extreme = a.x0;
  for (int j = 0; j < mpc.horizon(); ++j) {
    x = Next(m, x, a.d, plan(2 * j), plan(2 * j + 1));
    extreme = up > 0 ? std::max(extreme, x) : std::min(extreme, x);
  }
  const double lead = std::abs(x1 - a.x0);
  std::printf("on time: %.3f V after the horizon (late plant's lead %.3f V)\n", x, lead);
  EXPECT_LE(up * (extreme - a.r_to), c.delay_hedge_margin);
  EXPECT_GT(up * (x - a.r_to), -lead);
}

INSTANTIATE_TEST_SUITE_P(FromBelowAndAbove, DelayHedgeSide, ::testing::Bool());

// The hedged QP starts from the last tick's active set shifted a stage (from a hedged or a plain
// tick, and back): the same plan as a cold solve of the same tick (to the 1e-5 V that the dense
// solver is held to against Ipopt on the closed-loop QPs; measured 2-4e-6), from the same QP in no
// more iterations; also with the soft speed limit's slack and with motor 2's L1 split (other
// layouts).
TEST(DelayHedge, AWarmStartedHedgedSolveGivesTheColdPlan) {
  for (int layout = 0; layout < 3; ++layout) {
    MpcConfig c = ShippedConfig();
    if (layout == 1) c.soft_speed_limit = true;
    if (layout == 2) c.motor2_penalty = Motor2Penalty::kL1;
    CondensedMpc mpc(ReportPlantConfig(), c), cold(ReportPlantConfig(), c);
    const Approach a;
    for (const bool first_hedged : {true, false}) {
      for (const bool second_hedged : {true, false}) {
        SCOPED_TRACE("layout " + std::to_string(layout) + ", hedged " + std::to_string(first_hedged) + " then " +
                     std::to_string(second_hedged));
        mpc.Reset(a.x0);
        mpc.set_late_start(first_hedged ? a.Late(mpc) : kNaN);
        mpc.Solve(a.x0, a.d, a.r(), a.v_prev);
        ASSERT_EQ(mpc.hedged(), first_hedged);
        const double x0 = 0.6, v[2] = {mpc.plan()(0), mpc.plan()(1)};
        const double x1 = Next(mpc.model(Region::kPositive), x0, a.d, v[0], v[1]);
        mpc.set_late_start(second_hedged ? x1 : kNaN);
        const int warm_iterations = mpc.Solve(x0, a.d, a.r(), v).qp.iterations;
        ASSERT_EQ(mpc.hedged(), second_hedged);
        cold.Reset(x0);
        cold.set_late_start(second_hedged ? x1 : kNaN);
        const int cold_iterations = cold.Solve(x0, a.d, a.r(), v).qp.iterations;
        EXPECT_LE((mpc.plan() - cold.plan()).lpNorm<Eigen::Infinity>(), 1e-5);
        // From the other QP the seed holds bounds of the other problem's optimum: no fewer
        // iterations promised there.
        if (first_hedged == second_hedged) {
          EXPECT_LE(warm_iterations, cold_iterations);
        }
      }
    }
  }
}

TEST(DelayHedge, ALatePlantPastTheMarginIsHeldWhereItIs) {
  const MpcConfig c = ShippedConfig();
  CondensedMpc mpc(ReportPlantConfig(), c);
  Approach a;
  a.x0 = 0.9;  // a late plant already at 1.3 V, past 1 V + margin whatever the plan does
  const double x1 = 1.3;
  mpc.Reset(a.x0);
  mpc.set_late_start(kNaN);
  const double plain_v = mpc.Solve(a.x0, a.d, a.r(), a.v_prev).v[0];
  const double plain = LateExtreme(mpc, Region::kPositive, x1, a.d, mpc.plan(), 1.0);
  mpc.Reset(a.x0);
  mpc.set_late_start(x1);
  const MpcStep& step = mpc.Solve(a.x0, a.d, a.r(), a.v_prev);
  ASSERT_TRUE(mpc.hedged());
  ASSERT_EQ(step.qp.status, QpStatus::kSolved);
  const double hedged = LateExtreme(mpc, Region::kPositive, x1, a.d, mpc.plan(), 1.0);
  std::printf("late plant at %.2f V: %.3f V at most under the plain plan, %.3f V hedged\n", x1, plain, hedged);
  EXPECT_GT(plain, x1 + 0.05);  // the plain plan pushes the on-time plant on to 1 V
  EXPECT_LE(hedged, x1 + 1e-6);
  EXPECT_LT(step.v[0], plain_v);
  // A late start is for one Solve: the next one without it is plain.
  mpc.set_late_start(a.Late(mpc));
  mpc.Solve(a.x0, a.d, a.r(), a.v_prev);
  mpc.Solve(a.x0, a.d, a.r(), a.v_prev);
  EXPECT_FALSE(mpc.hedged());
}

// A preview that holds no value to the horizon's end (a 4 Hz sine) has no landing to hedge: the
// tick solves the plain QP, to the same plan.
TEST(DelayHedge, WithoutALandingInViewThePlainQpSolves) {
  const MpcConfig c = ShippedConfig();
  CondensedMpc mpc(ReportPlantConfig(), c);
  Approach a;
  a.x0 = 3.0;
  std::vector<double> sine(static_cast<std::size_t>(mpc.horizon()));
  for (std::size_t i = 0; i < sine.size(); ++i)
    sine[i] = 3.0 + std::sin(2.0 * std::numbers::pi * 4.0 * 0.005 * static_cast<double>(i + 1));
  mpc.Reset(a.x0);
  mpc.set_late_start(kNaN);
  mpc.Solve(a.x0, a.d, sine, a.v_prev);
  const Eigen::VectorXd plain = mpc.plan();
  mpc.Reset(a.x0);
  mpc.set_late_start(a.Late(mpc));
  mpc.Solve(a.x0, a.d, sine, a.v_prev);
  EXPECT_FALSE(mpc.hedged());
  EXPECT_LE((mpc.plan() - plain).lpNorm<Eigen::Infinity>(), 1e-12);
  // The same sine held from its last stage on is a landing.
  sine.back() = sine[sine.size() - 2];
  mpc.Reset(a.x0);
  mpc.set_late_start(a.Late(mpc));
  mpc.Solve(a.x0, a.d, sine, a.v_prev);
  EXPECT_TRUE(mpc.hedged());
}

TEST(DelayHedge, OffAtAZeroMargin) {
  MpcConfig c = ShippedConfig();
  c.delay_hedge_margin = 0.0;
  CondensedMpc mpc(ReportPlantConfig(), c);
  const Approach a;
  mpc.Reset(a.x0);
  mpc.set_late_start(a.Late(mpc));
  mpc.Solve(a.x0, a.d, a.r(), a.v_prev);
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

// The late plant's stage-1 speed (the controller's LateStart) is the estimate through the commands
// written D + 1 .. 1 ticks ago, each over one tick of its region's model: here with D = 2 stated,
// against the same recursion by hand on the commands the controller wrote (a motor-2 command under
// its threshold is written as 0: the drives never get it).
TEST(DelayHedge, TheLateStartIsTheEstimateThroughTheCommandsInFlightAndOneMore) {
  PlantConfig plant = ReportPlantConfig();
  plant.command_delay_ticks = 2;
  MpcController mpc(plant, ShippedConfig());
  mpc.Reset(0.0);
  std::vector<double> preview(static_cast<std::size_t>(mpc.preview_length()), 3.0);
  std::vector<std::array<double, 2>> written;
  ControlInput in;
  in.preview = preview;
  in.r = 3.0;
  for (double y : {0.0, 0.3, 0.9, 1.6, 2.2}) {
    in.y = in.y_hat = y;
    const ControlOutput out = mpc.Compute(in);
    const MpcStep& step = mpc.last_step();
    written.push_back({out.u[0] == 0.0 ? 0.0 : step.v[0], out.u[1] == 0.0 ? 0.0 : step.v[1]});
  }
  const double y_hat = 2.5, d = -0.1;
  double x = y_hat;
  for (int ago = 3; ago >= 1; --ago) {
    const auto& v = written[written.size() - static_cast<std::size_t>(ago)];
    x = Next(Discretize(CombinedModel(plant, RegionOf(x)), plant.ts), x, d, v[0], v[1]);
  }
  EXPECT_NEAR(mpc.PredictThrough(3, 1, y_hat, d), x, 1e-12);
  EXPECT_NE(mpc.PredictThrough(3, 1, y_hat, d), mpc.PredictThroughDelay(y_hat, d));
}

TEST(DelayHedge, TheMarginIsBoundedAndTheErrorNamesTheKey) {
  EXPECT_EQ(testing::MpcConfigError("delay_hedge_margin", "0"), "(no error)");
  EXPECT_EQ(testing::MpcConfigError("delay_hedge_margin", "0.5"), "(no error)");
  // The key's line and the value's column in the shipped file.
  std::ifstream f(RIGMPC_SOURCE_DIR "/config/rig.yaml");
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find("  delay_hedge_margin: ");
  ASSERT_NE(at, std::string::npos);
  const std::string where = "rig.yaml:" + std::to_string(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n') + 1) +
                            ":" + std::to_string(std::string("  delay_hedge_margin: ").size() + 1);
  for (const char* bad : {"-0.01", "0.6", ".nan"}) {
    const std::string e = testing::MpcConfigError("delay_hedge_margin", bad);
    EXPECT_NE(e.find(where + ": mpc.delay_hedge_margin: must be"), std::string::npos) << e;
    EXPECT_NE(e.find(std::string(bad) == ".nan" ? "finite" : "in [0, 0.5]"), std::string::npos) << e;
  }
  EXPECT_NE(testing::MpcConfigError("delay_hedge_margin", "wide").find("expected a number"), std::string::npos);
}

}  // namespace
}  // namespace rigmpc
