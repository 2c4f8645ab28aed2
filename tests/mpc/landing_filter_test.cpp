// The landing filter (mpc.landing_time_constant, mpc/landing_filter.hpp): a step in the preview is
// tracked as a first-order approach from the old value, continued from tick to tick; a hold, a
// sine and the filter off leave the preview as it is; both MPC forms track the filtered preview,
// and at a hold the first move is the unfiltered one (the feedback is not slowed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>
#include <vector>

#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/mpc/condensed_mpc.hpp"
#include "rigmpc/mpc/landing_filter.hpp"
#include "rigmpc/mpc/sparse_mpc.hpp"
#include "mpc_config_error.hpp"

namespace rigmpc {
namespace {

constexpr double kTs = 0.005, kTau = 0.014;
const double kRho = std::exp(-kTs / kTau);

// The preview r[k+1 .. k+n] of a step from `from` to `to` at tick `step` (r[i] = to for i >= step).
std::vector<double> StepPreview(long k, long step, int n, double from, double to) {
  std::vector<double> r(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) r[static_cast<std::size_t>(j)] = k + 1 + j >= step ? to : from;
  return r;
}

TEST(LandingFilter, OffLeavesThePreviewAsItIs) {
  LandingFilter off(0.0, kTs, 20);
  EXPECT_FALSE(off.enabled());
  const std::vector<double> r = StepPreview(0, 5, 20, 0.0, 1.0);
  const std::span<const double> out = off.Shape(r);
  EXPECT_EQ(out.data(), r.data());
}

TEST(LandingFilter, AStepInViewIsAFirstOrderApproachFromTheOldValue) {
  LandingFilter f(kTau, kTs, 20);
  ASSERT_NEAR(f.rho(), kRho, 1e-15);
  const std::vector<double> r = StepPreview(0, 6, 20, 0.5, 1.5);  // stages 0 .. 4 hold 0.5
  const std::span<const double> out = f.Shape(r);
  ASSERT_EQ(out.size(), r.size());
  for (int j = 0; j < 5; ++j) EXPECT_EQ(out[static_cast<std::size_t>(j)], 0.5) << j;
  for (int j = 5; j < 20; ++j)
    EXPECT_NEAR(out[static_cast<std::size_t>(j)], 1.5 - std::pow(kRho, j - 4), 1e-12) << j;
}

TEST(LandingFilter, EachInstantKeepsItsFilteredValueFromTickToTick) {
  LandingFilter f(kTau, kTs, 20);
  std::vector<double> last;
  std::vector<double> first_stage;
  for (long k = 0; k < 60; ++k) {
    const std::vector<double> r = StepPreview(k, 10, 20, 0.0, -2.0);
    const std::span<const double> out = f.Shape(r);
    // Stage j now is the instant of stage j + 1 last tick.
    for (std::size_t j = 0; !last.empty() && j + 1 < out.size(); ++j) EXPECT_NEAR(out[j], last[j + 1], 1e-12) << k << " " << j;
    last.assign(out.begin(), out.end());
    first_stage.push_back(out[0]);
  }
  // r[k+1] over the ticks: the old value until the step's instant, then -2 (1 - rho^n).
  for (long k = 0; k < 60; ++k) {
    const long n = k + 1 - 10 + 1;  // ticks of the approach at instant k + 1
    const double expected = n <= 0 ? 0.0 : -2.0 * (1.0 - std::pow(kRho, static_cast<double>(n)));
    EXPECT_NEAR(first_stage[static_cast<std::size_t>(k)], expected, 1e-12) << k;
  }
  EXPECT_NEAR(first_stage.back(), -2.0, 2.0 * std::pow(kRho, 50));
}

TEST(LandingFilter, AHoldAndASineAreLeftAsTheyAre) {
  LandingFilter f(kTau, kTs, 20);
  const std::vector<double> hold(20, 2.0);
  for (int k = 0; k < 3; ++k) {
    const std::span<const double> out = f.Shape(hold);
    for (double v : out) EXPECT_EQ(v, 2.0);
  }
  std::vector<double> sine(20);
  for (int j = 0; j < 20; ++j) sine[static_cast<std::size_t>(j)] = 3.0 + std::sin(2.0 * std::numbers::pi * 4.0 * kTs * j);
  const std::span<const double> out = f.Shape(sine);
  EXPECT_EQ(out.data(), sine.data());
  // After the sine, a hold that follows starts from the sine's value, not from 2 V.
  const std::vector<double> after = StepPreview(0, 1, 20, 3.0, 3.0);
  EXPECT_EQ(f.Shape(after)[0], 3.0);
}

TEST(LandingFilter, AStepThatEntersMidApproachContinuesIt) {
  LandingFilter f(kTau, kTs, 10);
  for (long k = 0; k < 16; ++k) f.Shape(StepPreview(k, 12, 10, 0.0, 1.0));  // 5 ticks into 0 -> 1
  const double at = 1.0 - std::pow(kRho, 5);
  // The next step, to 2 V at instant 26, enters the tail: r[k+1] goes on from `at` toward 1 V.
  std::vector<double> r(10, 1.0);
  r[9] = 2.0;
  const std::span<const double> out = f.Shape(r);
  EXPECT_NEAR(out[0], 1.0 - std::pow(kRho, 6), 1e-12);
  EXPECT_LT(out[0] - at, (1.0 - kRho) * (1.0 - at) + 1e-12);
  EXPECT_NEAR(out[9], 2.0 - kRho * (2.0 - out[8]), 1e-12);
}

TEST(LandingFilter, APreviewShorterOrLongerThanTheHorizonIsHeldOrCut) {
  LandingFilter f(kTau, kTs, 10);
  f.Reset(0.0);
  const std::vector<double> shorter{0.0, 0.0, 1.0};  // the QP holds 1 V past it
  const std::span<const double> a = f.Shape(shorter);
  ASSERT_EQ(a.size(), 10u);
  EXPECT_EQ(a[1], 0.0);
  for (std::size_t j = 2; j < 10; ++j) EXPECT_NEAR(a[j], 1.0 - std::pow(kRho, static_cast<double>(j - 1)), 1e-12) << j;
  LandingFilter g(kTau, kTs, 10);
  g.Reset(0.0);
  const std::vector<double> longer(30, 1.0);
  const std::span<const double> b = g.Shape(longer);
  ASSERT_EQ(b.size(), 10u);
  EXPECT_NEAR(b[0], 1.0 - kRho, 1e-12);
  LandingFilter h(kTau, kTs, 10);
  h.Reset(0.0);
  const std::vector<double> one{1.0};  // a plain setpoint
  EXPECT_NEAR(h.Shape(one)[0], 1.0 - kRho, 1e-12);
}

TEST(LandingFilter, AfterAResetAStepInViewIsApproachedFromTheSpeed) {
  LandingFilter f(kTau, kTs, 20);
  for (long k = 0; k < 40; ++k) f.Shape(StepPreview(k, 5, 20, 0.0, 3.0));  // converged on 3 V
  f.Reset(0.5);
  const std::vector<double> hold(20, 3.0);
  EXPECT_NEAR(f.Shape(hold)[0], 3.0 - kRho * 2.5, 1e-12);
}

MpcConfig Config(double tau) {
  MpcConfig c = ParseMpcConfig(LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml").root["mpc"]);
  c.landing_time_constant = tau;
  return c;
}

PlantConfig Plant() { return LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml").plant; }

TEST(LandingFilter, TheMpcTracksTheFilteredStepAndTheFormsAgree) {
  // A hold at 1.95 V, then a step to 2 V at the next tick: a gap the drives close in one tick.
  const PlantConfig plant = Plant();
  CondensedMpc plain(plant, Config(0.0)), filtered(plant, Config(kTau));
  SparseMpc sparse(plant, Config(kTau));
  const std::vector<double> before(20, 1.95), step(20, 2.0);
  const double v_prev[2] = {1.3, 0.0};
  double next[2] = {};
  for (CondensedMpc* m : {&plain, &filtered}) {
    m->Reset(1.95);
    m->Solve(1.95, 0.0, before, v_prev);
    next[m == &plain ? 0 : 1] = m->Solve(1.95, 0.0, step, v_prev).predicted_next;
  }
  EXPECT_GT(next[0] - 1.95, 0.6 * 0.05);                         // the plain plan lands in a tick or two
  EXPECT_NEAR(next[1] - 1.95, (1.0 - kRho) * 0.05, 0.1 * 0.05);  // the filtered one closes 1 - rho
  sparse.Reset(1.95);
  sparse.Solve(1.95, 0.0, before, v_prev);
  const MpcStep& s = sparse.Solve(1.95, 0.0, step, v_prev);
  EXPECT_NEAR(s.predicted_next, next[1], 1e-4);
}

TEST(LandingFilter, AtAHoldTheFirstMoveIsTheUnfilteredOne) {
  // A brake has pulled the shaft 0.1 V under a held 2 V: the filter, converged on the hold, does
  // not slow the way back.
  const PlantConfig plant = Plant();
  CondensedMpc plain(plant, Config(0.0)), filtered(plant, Config(kTau));
  const std::vector<double> hold(20, 2.0);
  const double v_prev[2] = {1.2, 0.0};
  for (CondensedMpc* m : {&plain, &filtered}) {
    m->Reset(2.0);
    for (int k = 0; k < 5; ++k) m->Solve(2.0, -0.3, hold, v_prev);
  }
  const double p = plain.Solve(1.9, -0.3, hold, v_prev).v[0];
  const double f = filtered.Solve(1.9, -0.3, hold, v_prev).v[0];
  EXPECT_NEAR(f, p, 1e-9);
}

TEST(LandingFilter, TheDelayHedgeReadsThePreviewItself) {
  // The hedge's rows hold a plant a tick late within the margin of the preview's target, whatever
  // the cost tracks: their bounds are the same with the filter on.
  const PlantConfig plant = Plant();
  CondensedMpc plain(plant, Config(0.0)), filtered(plant, Config(kTau));
  const std::vector<double> before(20, 0.0), step(20, 1.0);
  const double v_prev[2] = {2.0, 1.5};
  for (CondensedMpc* m : {&plain, &filtered}) {
    m->Reset(0.4);
    m->Solve(0.4, 0.0, before, v_prev);
    m->set_late_start(0.55);
    m->Solve(0.4, 0.0, step, v_prev);
    ASSERT_TRUE(m->hedged());
  }
  const QpData& a = plain.hedged_qp(Region::kPositive);
  const QpData& b = filtered.hedged_qp(Region::kPositive);
  const int rows = 2 * (plain.horizon() - 1);
  EXPECT_EQ(a.ubA.tail(rows), b.ubA.tail(rows));
  EXPECT_EQ(a.lbA.tail(rows), b.lbA.tail(rows));
  EXPECT_NE(a.g, b.g);  // while the cost's reference differs
}

TEST(LandingFilter, TheTimeConstantIsBoundedAndTheErrorNamesTheKey) {
  EXPECT_EQ(testing::MpcConfigError("landing_time_constant", "0"), "(no error)");
  EXPECT_EQ(testing::MpcConfigError("landing_time_constant", "0.1"), "(no error)");
  // The key's line and the value's column in the shipped file.
  std::ifstream file(RIGMPC_SOURCE_DIR "/config/rig.yaml");
  const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const std::string key = "  landing_time_constant: ";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::string where = "rig.yaml:" +
                            std::to_string(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n') + 1) +
                            ":" + std::to_string(key.size() + 1);
  for (const char* bad : {"-0.001", "0.2", ".nan"}) {
    const std::string e = testing::MpcConfigError("landing_time_constant", bad);
    EXPECT_NE(e.find(where + ": mpc.landing_time_constant: must be"), std::string::npos) << e;
    EXPECT_NE(e.find(std::string(bad) == ".nan" ? "finite" : "in [0, 0.1]"), std::string::npos) << e;
  }
}

}  // namespace
}  // namespace rigmpc
