// The hot path allocates nothing: 10,000 ticks of the tick loop (emulator read, supervisor,
// estimator, MPC with its dense QP, supervisor limits, write, log push) under a counting malloc.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "rigmpc/control/closed_loop.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/control/open_loop.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/io/run_log.hpp"
#include "rigmpc/model/identify_experiment.hpp"
#include "rigmpc/model/rig_config.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define RIGMPC_COUNTING_MALLOC 0  // ASan owns malloc
#else
#define RIGMPC_COUNTING_MALLOC 1
#endif

namespace {
// Allocations made by the thread that has counting on (the loop thread only; the logger's writer
// thread may allocate its FILE buffer).
thread_local bool t_counting = false;
std::atomic<long> g_allocations{0};
}  // namespace

#if RIGMPC_COUNTING_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(align, n);
  return *out ? 0 : 12;
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(align, n);
}
void free(void* p) { __libc_free(p); }
}
#endif

namespace rigmpc {
namespace {

// Opens the counting window from tick `from` to tick `to` of the loop; counts the ticks in it whose
// MPC (when `mpc` is one) solved the delay hedge's QP, and those where the estimator took the exact
// update after a detected step.
class CountingWindow final : public StatusListener {
 public:
  CountingWindow(long from, long to, const MpcController* mpc, const SpeedEstimator* est)
      : from_(from), to_(to), mpc_(mpc), est_(est) {}
  void OnTick(long k, const TickRecord& /*r*/, long /*misses*/) noexcept override {
    if (k == from_) t_counting = true;
    if (k == to_) t_counting = false;
    if (!t_counting) return;
    ++ticks_;
    if (mpc_ && mpc_->mpc().condensed()->hedged()) ++hedged_;
    // The flag at the end of the last tick: this tick took the exact update for it.
    if (settling_last_) ++settling_;
    settling_last_ = est_ && est_->step_settling();
  }
  long ticks() const { return ticks_; }
  long hedged() const { return hedged_; }
  long settling() const { return settling_; }

 private:
  long from_, to_;
  const MpcController* mpc_;
  const SpeedEstimator* est_;
  long ticks_{}, hedged_{}, settling_{};
  bool settling_last_{false};
};

[[maybe_unused]] Scenario LongScenario() {  // unused where the sanitizers own malloc
  // 60 s: steps across the range, brake steps, a 4 Hz sine, repeated.
  std::string yaml = "duration: 60.0\nreference:\n  - {t: 0.0, hold: 0.0}\n";
  std::string brake = "brake:\n  - {t: 0.0, hold: 0.0}\n";
  for (int i = 0; i < 6; ++i) {
    const double t = 10.0 * i;
    yaml += "  - {t: " + std::to_string(t + 0.5) + ", hold: 6.0}\n";
    yaml += "  - {t: " + std::to_string(t + 2.5) + ", hold: -6.0}\n";
    yaml += "  - {t: " + std::to_string(t + 4.5) + ", sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}\n";
    yaml += "  - {t: " + std::to_string(t + 7.0) + ", hold: 2.0}\n";
    brake += "  - {t: " + std::to_string(t + 7.5) + ", hold: 0.6}\n";
    brake += "  - {t: " + std::to_string(t + 9.0) + ", hold: 0.0}\n";
  }
  return ParseScenario(YamlNode::LoadString(yaml + brake, "long.yaml"), "long");
}

TEST(HotPath, TenThousandTicksAllocateNothing) {
#if !RIGMPC_COUNTING_MALLOC
  GTEST_SKIP() << "the sanitizer build replaces malloc; the Release build runs this test";
#else
  const std::string dir = RIGMPC_SOURCE_DIR;
  const RigConfigFile rig = LoadRigConfig(dir + "/config/rig.yaml");
  const RigConfigFile landing =
      LoadRigConfig(dir + "/config/rig.yaml", {ParseConfigOverride("mpc.landing_time_constant=0.014")});
  const SimulationSetup setup = LoadSimulationSetup(dir + "/config/rig.yaml", dir + "/config/emulator.yaml");
  struct Case {
    const char* name;        // the run's label (its log's name)
    const char* controller;  // MakeController's name
    const RigConfigFile* config;
  };
  const Case cases[] = {{"mpc", "mpc", &rig}, {"mpc_landing_filter", "mpc", &landing}, {"lqi", "lqi", &rig}, {"lqr", "lqr", &rig}};
  for (const Case& c : cases) {
    const char* name = c.name;
    std::unique_ptr<Controller> controller = MakeController(c.controller, *c.config);
    RigEmulator emulator(setup.emulator, setup.plant.ts);
    EmulatorPlant plant(emulator);
    ClosedLoop loop(setup.plant, setup.estimator, setup.supervisor, *controller);
    const std::string log = ::testing::TempDir() + "/hot_path_" + name + ".csv";
    RunLogger logger(log);
    const auto* mpc = dynamic_cast<const MpcController*>(controller.get());
    CountingWindow window(100, 10100, mpc, &loop.estimator());
    LoopOptions opt;
    opt.clock = ClockMode::kFast;
    opt.ts = setup.plant.ts;
    opt.status = &window;
    opt.truth = &emulator;
    g_allocations = 0;
    const LoopResult result = loop.Run(plant, LongScenario(), opt, logger);
    t_counting = false;
    logger.Close();
    EXPECT_EQ(result.reason, StopReason::kScenarioEnd) << name << ": " << result.message;
    EXPECT_EQ(window.ticks(), 10000) << name;
    EXPECT_EQ(g_allocations.load(), 0) << name << ": heap allocations in 10,000 ticks";
    // The window holds the brake steps, whose size's covariance the exact update follows while it
    // settles, and with the shipped config the first approach before the delay is learnt (the
    // hedged QP's ticks; with the landing filter on, none falls in the window).
    if (mpc) {
      EXPECT_GT(window.settling(), 0) << name;
      if (c.config == &rig) {
        EXPECT_GT(window.hedged(), 0) << name;
      }
    }
    EXPECT_EQ(logger.dropped(), 0) << name;
  }
#endif
}

// An identification experiment through the loop: the open-loop controller and the log sink too.
TEST(HotPath, AnOpenLoopExperimentAllocatesNothing) {
#if !RIGMPC_COUNTING_MALLOC
  GTEST_SKIP() << "the sanitizer build replaces malloc; the Release build runs this test";
#else
  const std::string dir = RIGMPC_SOURCE_DIR;
  const SimulationSetup setup = LoadSimulationSetup(dir + "/config/rig.yaml", dir + "/config/emulator.yaml");
  const Scenario scenario = StepExperimentScenario(ReportStepExperiments()[0]);
  RigEmulator emulator(setup.emulator, setup.plant.ts);
  EmulatorPlant plant(emulator);
  IdentLogSink sink(static_cast<std::size_t>(scenario.Ticks(setup.plant.ts)));
  CountingWindow window(100, 5100, nullptr, nullptr);
  LoopOptions opt;
  opt.status = &window;
  g_allocations = 0;
  const LoopResult result =
      RunOpenLoop(plant, scenario, OpenLoopSetup{setup.plant, setup.estimator, setup.supervisor}, opt, sink);
  t_counting = false;
  EXPECT_EQ(result.reason, StopReason::kScenarioEnd) << result.message;
  EXPECT_EQ(window.ticks(), 5000);
  EXPECT_EQ(g_allocations.load(), 0) << "heap allocations in 5,000 open-loop ticks";
  EXPECT_EQ(sink.dropped(), 0);
#endif
}

TEST(HotPath, CountingMallocSeesAnAllocation) {
  // The counter itself works: a vector growing inside the window is seen.
#if !RIGMPC_COUNTING_MALLOC
  GTEST_SKIP() << "sanitizer build";
#else
  g_allocations = 0;
  t_counting = true;
  auto* volatile p = new std::vector<double>(100);
  t_counting = false;
  delete p;
  EXPECT_GE(g_allocations.load(), 1);
#endif
}

}  // namespace
}  // namespace rigmpc
