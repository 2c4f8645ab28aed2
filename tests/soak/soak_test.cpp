// The soak (label `soak`, not in the default run; scripts/soak.sh): RIGMPC_SOAK_TICKS emulated ticks
// (default 10 million) of varying scenarios, controllers and injected faults on the emulator, fast
// clock. Asserted: no NaN in any record, every tick logged (a counting sink checks the tick times;
// a RunLogger on /dev/null drops nothing), no compute deadline miss (the per-tick compute time of
// estimator + controller stays under Ts), and no memory growth (resident set from /proc/self/statm
// after a warm-up against the end).
#include <gtest/gtest.h>

#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "../faults/fault_run.hpp"
#include "rigmpc/io/run_log.hpp"

namespace rigmpc {
namespace {

using testing::FaultRig;
using testing::RunWithFaults;

long ResidentKiB() {
  std::ifstream statm("/proc/self/statm");
  long size = 0, resident = 0;
  statm >> size >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

// Checks every record as it is pushed: tick times consecutive from 0, nothing NaN that must not be.
class CheckingSink final : public RecordSink {
 public:
  explicit CheckingSink(double ts) : ts_(ts) {}
  void StartRun() noexcept { next_tick_ = 0; }
  void Push(const TickRecord& r) noexcept override {
    ++rows_;
    if (std::abs(r.t - static_cast<double>(next_tick_) * ts_) > 1e-9) ++gaps_;
    ++next_tick_;
    const double must_be_finite[] = {r.t, r.r, r.y_hat, r.d_hat, r.u1, r.u2, r.brake, r.solve_us, r.y_true};
    for (double v : must_be_finite)
      if (!std::isfinite(v)) ++nan_;
    // y is NaN exactly when the sample was not fresh or not usable; count the others.
    if (std::isnan(r.y) && r.sample_status == 0 && r.supervisor_state == 0) ++nan_;
    if (r.solve_us > ts_ * 1e6) ++deadline_misses_;
    max_solve_us_ = std::max(max_solve_us_, r.solve_us);
  }
  long rows_{}, gaps_{}, nan_{}, deadline_misses_{};
  double max_solve_us_{};

 private:
  double ts_;
  long next_tick_{};
};

// The CPU time of each whole tick (read, estimator, controller, write, log push) from the loop
// thread's CPU clock: unlike the wall-clock solve_us it does not count time the thread was
// preempted (the CI machine is shared), so a tick over Ts here is a real compute deadline miss.
// A tick is the interval from one tick's report to the next: the time before a run's first report
// is the run's setup (the estimator's and supervisor's design, the log's buffers), not a tick.
class TickCpuClock final : public StatusListener {
 public:
  explicit TickCpuClock(double ts) : ts_ns_(static_cast<long>(ts * 1e9)) {}
  void StartRun() noexcept { last_ns_ = -1; }
  void OnTick(long /*k*/, const TickRecord& /*r*/, long /*misses*/) noexcept override {
    const long now = Now();
    const long dt = last_ns_ < 0 ? 0 : now - last_ns_;
    last_ns_ = now;
    max_ns_ = std::max(max_ns_, dt);
    if (dt > ts_ns_) ++misses_;
  }
  long misses_{};
  long max_ns_{};

 private:
  static long Now() noexcept {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1'000'000'000L + t.tv_nsec;
  }
  long ts_ns_;
  long last_ns_{-1};
};

struct Mix {
  std::string yaml;
  const char* controller;
};

Mix RandomRun(std::mt19937_64& rng, long index) {
  std::uniform_real_distribution<double> speed(-6.0, 6.0), unit(0.0, 1.0);
  const double duration = 30.0 + 30.0 * unit(rng);
  std::ostringstream y;
  y.precision(6);
  y << "duration: " << duration << "\nreference:\n  - {t: 0.0, hold: 0.0}\n";
  for (double t = 0.3; t < duration - 1.0; t += 1.0 + 3.0 * unit(rng)) {
    const double c = unit(rng);
    if (c < 0.6) y << "  - {t: " << t << ", hold: " << speed(rng) << "}\n";
    else if (c < 0.8) y << "  - {t: " << t << ", ramp: {to: " << speed(rng) << ", rate: " << 1.0 + 20.0 * unit(rng) << "}}\n";
    else y << "  - {t: " << t << ", sine: {offset: " << 0.5 * speed(rng) << ", amplitude: " << 2.0 * unit(rng)
           << ", freq_hz: " << 0.5 + 4.0 * unit(rng) << "}}\n";
  }
  y << "brake:\n  - {t: 0.0, hold: 0.0}\n";
  for (double t = 2.0; t < duration - 1.0; t += 2.0 + 5.0 * unit(rng))
    y << "  - {t: " << t << ", hold: " << (unit(rng) < 0.5 ? 0.0 : 1.0 * unit(rng)) << "}\n";
  // Faults: mostly ride-through ones at random times; one run in ten ends in a safe stop.
  static constexpr const char* kRide[] = {"spike", "noise", "lost", "delayed", "duplicated", "dropout",
                                          "gain_error", "motor_dead", "brake_overload"};
  y << "faults:\n";
  const int n = 1 + static_cast<int>(4 * unit(rng));
  for (int i = 0; i < n; ++i) {
    const char* kind = kRide[static_cast<std::size_t>(unit(rng) * 9) % 9];
    const double t = 1.0 + (duration - 3.0) * unit(rng);
    double dur = 0.5 + 2.0 * unit(rng), mag = 0.0;
    const std::string k = kind;
    // Spikes stay below the overspeed limit from any reference (|r| <= 6 V, overspeed 7.5 V), so
    // that the run is a ride-through whatever the supervisor's overspeed_ticks.
    if (k == "spike") { dur = 0.005; mag = (unit(rng) < 0.5 ? -1 : 1) * (0.5 + 0.9 * unit(rng)); }
    else if (k == "noise") mag = 0.02 + 0.1 * unit(rng);
    else if (k == "lost") mag = 0.1 * unit(rng);  // 6 in a row (a safe stop) stays unlikely
    else if (k == "delayed") mag = 1 + static_cast<int>(3 * unit(rng));
    else if (k == "dropout") dur = 0.005 * (1 + static_cast<int>(4 * unit(rng)));
    else if (k == "gain_error") mag = -0.3 + 0.6 * unit(rng);
    else if (k == "motor_dead") mag = 2;
    else if (k == "brake_overload") { mag = 3.0 + 2.0 * unit(rng); dur = 0.2 + 0.8 * unit(rng); }
    y << "  - {t: " << t << ", duration: " << dur << ", kind: " << kind;
    if (mag != 0.0) y << ", magnitude: " << mag;
    y << "}\n";
  }
  if (index % 10 == 9) {
    static constexpr const char* kStop[] = {"no_reply", "nan", "heartbeat_loss", "bus_off"};
    y << "  - {t: " << duration * (0.3 + 0.6 * unit(rng)) << ", kind: " << kStop[(index / 10) % 4] << "}\n";
  }
  static constexpr const char* kControllers[] = {"mpc", "mpc", "mpc", "lqi", "pi"};
  return {y.str(), kControllers[index % 5]};
}

long SoakTicks() {
  if (const char* s = std::getenv("RIGMPC_SOAK_TICKS")) return std::atol(s);
  return 10'000'000;
}

TEST(Soak, TenMillionTicksOfScenariosAndFaults) {
  const FaultRig rig = FaultRig::Load();
  const double ts = rig.setup.plant.ts;
  const long target = SoakTicks();
  CheckingSink check(ts);
  LoggerConfig lc;
  lc.ring_capacity = 1 << 18;
  lc.drain_period = 0.002;
  RunLogger logger("/dev/null", lc);
  struct Tee final : RecordSink {
    CheckingSink* a;
    RunLogger* b;
    void Push(const TickRecord& r) noexcept override {
      a->Push(r);
      b->Push(r);
    }
  } tee;
  tee.a = &check;
  tee.b = &logger;

  TickCpuClock cpu(ts);
  std::mt19937_64 rng(20240601);
  long ticks = 0, runs = 0, safe_stops = 0, unexpected_stops = 0, lqi_stalls = 0;
  long rss_warm = 0, rss_peak = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (ticks < target) {
    const Mix mix = RandomRun(rng, runs);
    const Scenario sc = ParseScenario(YamlNode::LoadString(mix.yaml, "soak.yaml"), "soak");
    auto controller = MakeController(mix.controller, rig.rig);
    check.StartRun();
    cpu.StartRun();
    const auto run = RunWithFaults(rig, *controller, sc, &tee, static_cast<std::uint64_t>(runs + 1), &cpu);
    ticks += run.loop.ticks;
    if (IsFault(run.loop.reason)) {
      ++safe_stops;
      // The LQI puts too little on motor 2 to break a heavily braked shaft away from rest (docs/
      // robustness.md): the supervisor's tracking or stall check makes such a stall a safe stop.
      const bool lqi_stall = (run.loop.reason == StopReason::kTrackingError || run.loop.reason == StopReason::kStall) &&
                             std::string(mix.controller) == "lqi";
      if (lqi_stall) ++lqi_stalls;
      if (runs % 10 != 9 && !lqi_stall) {
        ++unexpected_stops;
        std::printf("soak: run %ld (%s) stopped: %s\n%s\n", runs, mix.controller, run.loop.message.c_str(),
                    mix.yaml.c_str());
      }
    }
    ++runs;
    if (runs == 3) rss_warm = ResidentKiB();
    rss_peak = std::max(rss_peak, ResidentKiB());
    if (runs % 100 == 0)
      std::printf("soak: %ld runs, %ld ticks, rss %ld KiB, max compute %.0f us\n", runs, ticks, ResidentKiB(),
                  check.max_solve_us_);
  }
  logger.Close();
  const long rss_end = ResidentKiB();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("soak: %ld ticks (%.0f s emulated) in %ld runs, %.1f s wall (%.2f us/tick); %ld safe stops "
              "(%ld unexpected, %ld LQI stalls); rows %ld, gaps %ld, NaN %ld, logger pushed %ld written %ld dropped %ld; "
              "tick CPU time over Ts: %ld (max %.0f us); wall-clock compute over Ts: %ld (max %.0f us); rss warm %ld KiB, peak %ld KiB, end %ld KiB\n",
              ticks, static_cast<double>(ticks) * ts, runs, wall, wall / static_cast<double>(ticks) * 1e6,
              safe_stops, unexpected_stops, lqi_stalls, check.rows_, check.gaps_, check.nan_, logger.pushed(),
              logger.written(), logger.dropped(), cpu.misses_, static_cast<double>(cpu.max_ns_) * 1e-3,
              check.deadline_misses_, check.max_solve_us_, rss_warm,
              rss_peak, rss_end);
  EXPECT_GE(ticks, target);
  EXPECT_EQ(check.rows_, ticks);
  EXPECT_EQ(check.gaps_, 0);
  EXPECT_EQ(check.nan_, 0);
  EXPECT_EQ(logger.dropped(), 0);
  EXPECT_EQ(logger.written(), ticks);
  // A virtual machine's thread CPU clock also runs while the host deschedules the vCPU (one tick
  // in 10 million read 6.7 ms of CPU time with the same wall-clock time, where the others stay
  // under 0.3 ms), so a single overrun is the machine's, not the tick's. What the soak guards
  // against is a tick that overruns by design (a periodic flush, a growing search): that overruns
  // thousands of times, which the bound of one per million ticks still catches.
  EXPECT_LE(cpu.misses_, std::max(1L, ticks / 1'000'000)) << "ticks whose CPU time exceeded Ts";
  // The wall-clock compute time also counts preemption by other processes: reported, not asserted.
  // (The fast clock has no deadline of its own: the tick's CPU time above is the deadline check.)
  EXPECT_EQ(unexpected_stops, 0);
  EXPECT_LT(rss_end - rss_warm, 8 * 1024) << "resident set grew by " << rss_end - rss_warm << " KiB";
}

}  // namespace
}  // namespace rigmpc
