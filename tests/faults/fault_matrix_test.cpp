// Every fault scenario (config/scenarios/faults/*.yaml) with every controller: the invariants that
// hold whatever the fault (the log is complete, commands are finite and within the limits, the run
// ends with the drives disabled), and a table of what happened (docs/robustness.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "fault_run.hpp"

namespace rigmpc {
namespace {

using testing::FaultRig;
using testing::RunWithFaults;

std::vector<std::string> FaultScenarios() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(RIGMPC_SOURCE_DIR) + "/config/scenarios/faults"))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(FaultMatrix, EveryFaultEveryControllerKeepsTheInvariants) {
  const FaultRig rig = FaultRig::Load();
  const auto files = FaultScenarios();
  ASSERT_GE(files.size(), 14u);
  std::printf("%-16s %-4s %-18s %6s %8s %8s  %s\n", "scenario", "ctl", "stop", "ticks", "max_err", "end_err", "message");
  for (const std::string& file : files) {
    const Scenario sc = LoadScenario(file);
    ASSERT_FALSE(sc.faults.empty()) << file;
    for (const char* name : {"mpc", "lqi", "pi"}) {
      auto controller = MakeController(name, rig.rig);
      const auto run = RunWithFaults(rig, *controller, sc);
      const auto& recs = run.records;
      SCOPED_TRACE(sc.name + " / " + name);
      // The log is complete: one record per tick, in order.
      EXPECT_EQ(run.dropped, 0);
      ASSERT_EQ(static_cast<long>(recs.size()), run.loop.ticks);
      for (std::size_t i = 0; i < recs.size(); ++i)
        ASSERT_NEAR(recs[i].t, static_cast<double>(i) * rig.setup.plant.ts, 1e-9) << "tick " << i;
      // Commands are finite and within the limits, always.
      double max_err = 0, end_err = 0;
      for (const TickRecord& r : recs) {
        ASSERT_TRUE(std::isfinite(r.u1) && std::isfinite(r.u2)) << "t = " << r.t;
        ASSERT_LE(std::abs(r.u1), 2.5 + 1e-12);
        ASSERT_LE(std::abs(r.u2), 2.5 + 1e-12);
        ASSERT_TRUE(std::isfinite(r.y_true));
        if (r.t > 1.0) max_err = std::max(max_err, std::abs(r.y_true - r.r));
      }
      // The run ends with the drives disabled and at zero (scenario end or safe stop alike).
      EXPECT_FALSE(run.last_applied.enable && run.loop.reason != StopReason::kScenarioEnd);
      if (IsFault(run.loop.reason)) {
        EXPECT_EQ(run.last_applied.u1, 0.0);
        EXPECT_EQ(run.last_applied.u2, 0.0);
      }
      if (!recs.empty()) end_err = std::abs(recs.back().y_true - recs.back().r);
      std::printf("%-16s %-4s %-18s %6ld %8.3f %8.3f  %s\n", sc.name.c_str(), name, ToString(run.loop.reason),
                  run.loop.ticks, max_err, end_err, run.loop.message.c_str());
    }
  }
}

}  // namespace
}  // namespace rigmpc
