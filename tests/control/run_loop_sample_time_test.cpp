// The loop hands the estimator each sample's time (control/run_loop.cpp), so that a sample that is
// not newer than the last one fused - a duplicated frame, the first ticks of a growing delay - is
// dropped as stale instead of being fused a second time.
#include <gtest/gtest.h>

#include "rigmpc/control/closed_loop.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/io/emulator_plant.hpp"

namespace rigmpc {
namespace {

// The emulator, but at the listed ticks the previous tick's sample arrives again.
class RepeatingPlant final : public Plant {
 public:
  RepeatingPlant(RigEmulator& emu, std::vector<long> repeat_at) : inner_(emu), repeat_at_(std::move(repeat_at)) {}
  void Start() override { inner_.Start(); }
  PlantSample Read(long k) noexcept override {
    PlantSample s = inner_.Read(k);
    for (long r : repeat_at_)
      if (r == k) s = last_;
    last_ = s;
    return s;
  }
  void Write(long k, const RigCommand& c) noexcept override { inner_.Write(k, c); }
  void Stop() noexcept override { inner_.Stop(); }
  std::string name() const override { return "repeating"; }

 private:
  EmulatorPlant inner_;
  std::vector<long> repeat_at_;
  PlantSample last_{};
};

long StaleAfterRun(const std::vector<long>& repeat_at) {
  const std::string dir = RIGMPC_SOURCE_DIR;
  const RigConfigFile rig = LoadRigConfig(dir + "/config/rig.yaml");
  const SimulationSetup setup = LoadSimulationSetup(rig, dir + "/config/emulator.yaml");
  RigEmulator emu(setup.emulator, setup.plant.ts);
  RepeatingPlant plant(emu, repeat_at);
  auto controller = MakeController("mpc", rig);
  ClosedLoop loop(setup.plant, setup.estimator, setup.supervisor, *controller);
  LoopOptions opt;
  opt.clock = ClockMode::kFast;
  opt.ts = setup.plant.ts;
  const Scenario sc = LoadScenario(dir + "/config/scenarios/steps_small.yaml");
  VectorSink sink(4000);
  const LoopResult r = loop.Run(plant, sc, opt, sink);
  EXPECT_EQ(r.reason, StopReason::kScenarioEnd) << r.message;
  return loop.estimator().stale();
}

TEST(RunLoopSampleTime, RepeatedSamplesAreDroppedAsStale) {
  EXPECT_EQ(StaleAfterRun({}), 0);
  EXPECT_EQ(StaleAfterRun({100, 200, 201, 202, 900}), 5);
}

}  // namespace
}  // namespace rigmpc
