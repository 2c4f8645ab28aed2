#include "rigmpc/harness/robustness.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/time_optimal.hpp"

namespace rigmpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The requirements' bounds (the rig's R1-R5, section 3.1 of the report, and the metric definitions).
constexpr double kSettleMax = 0.5;          // R1 [s]
constexpr double kOvershootPct = 2.0;       // or kOvershootV, whichever is larger
constexpr double kOvershootV = 0.025;
constexpr double kLimitCycleRatio = 1.5;    // steady RMS(y - r) over the tachometer noise
constexpr double kRecoveryMax = 0.15;       // R3 [s]
constexpr double kGainDb = 1.0;             // R4
constexpr double kPhaseDeg = 10.0;
constexpr double kMotor2Share = 0.005;      // R5: motor 2 where motor 1 has headroom

// Worst = largest; NaN inputs are skipped, an empty set stays NaN.
void Worst(double& acc, double v) {
  if (std::isnan(v)) return;
  acc = std::isnan(acc) ? v : std::max(acc, v);
}
// Furthest from zero, keeping the sign.
void WorstSigned(double& acc, double v) {
  if (std::isnan(v)) return;
  if (std::isnan(acc) || std::abs(v) > std::abs(acc)) acc = v;
}

struct Job {
  std::size_t plant, controller, scenario;
};

// One thread's own config (yaml-cpp nodes are not shared across threads) and simulation setup.
struct Worker {
  RigConfigFile config;
  SimulationSetup setup;
  MetricsOptions metrics;
  std::size_t bound_plant;  // the plant metrics.step_bound is for
};

// body(i, worker) for every i in [0, n) on options.jobs threads; the first exception stops them all
// and is rethrown.
template <class Body>
void ParallelFor(std::size_t n, const RobustnessOptions& options, const PlantFamily& family, const Body& body) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto run = [&] {
    try {
      Worker w{LoadRigConfig(options.rig_config, options.overrides), {}, {}, family.plants.size()};
      w.setup = LoadSimulationSetup(w.config, family.base);
      w.metrics.ts = w.setup.plant.ts;
      for (std::size_t i; (i = next.fetch_add(1)) < n;) body(i, w);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::max(options.jobs, 1); ++t) threads.emplace_back(run);
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

// What each (plant, controller)'s estimator learnt on the warm-up scenario, plant-major; none where
// the warm-up ended on a fault (that run then starts from the config, as `run --learnt` would).
std::vector<std::optional<LearntPlant>> WarmUp(const PlantFamily& family, const RobustnessOptions& options,
                                               const Scenario& warm) {
  const std::size_t pairs = family.plants.size() * options.controllers.size();
  std::vector<std::optional<LearntPlant>> learnt(pairs);
  ParallelFor(pairs, options, family, [&](std::size_t i, Worker& w) {
    w.setup.emulator = family.plants[i / options.controllers.size()].emulator;
    const auto controller = MakeController(options.controllers[i % options.controllers.size()], w.config);
    const SimulationRun run = Simulate(*controller, w.setup, warm);
    if (!IsFault(run.loop.reason)) learnt[i] = run.learnt;
    if (options.ticks_done) options.ticks_done->fetch_add(warm.Ticks(w.setup.plant.ts));
  });
  return learnt;
}

}  // namespace

bool WithinOvershootBound(const StepMetric& s) noexcept {
  const double overshoot_v = s.overshoot_pct / 100.0 * std::abs(s.to - s.from);
  return s.overshoot_pct <= kOvershootPct || overshoot_v <= kOvershootV;
}

const std::vector<std::string>& RobustnessMetricNames() {
  static const std::vector<std::string> names{"settling_s", "overshoot_pct", "rms_noise", "recovery_s", "peak_dev",
                                              "gain_db",    "phase_deg",     "u_tv",      "motor2_headroom"};
  return names;
}

const std::vector<std::string>& RequirementNames() {
  static const std::vector<std::string> names{"R1", "overshoot", "no_limit_cycle", "R3", "R4", "R5"};
  return names;
}

RobustnessVerdict Judge(std::size_t plant, const std::string& controller, const EmulatorConfig& emulator,
                        const std::vector<const RobustnessRun*>& runs) {
  RobustnessVerdict v;
  v.plant = plant;
  v.controller = controller;
  double settle = kNaN, overshoot = kNaN, rms = kNaN, recovery = kNaN, peak = kNaN, gain = kNaN, phase = kNaN,
         tv = kNaN, m2 = kNaN;
  bool overshoot_ok = true;
  // The noise the tachometer adds to each sample: its Gaussian part and the rounding to its quantum.
  const double q = emulator.tach_quantum;
  const double noise = std::sqrt(emulator.tach_noise_std * emulator.tach_noise_std + q * q / 12.0);
  for (const RobustnessRun* run : runs) {
    if (v.stop.empty() && run->stop != StopReason::kScenarioEnd) v.stop = ToString(run->stop);
    const RunMetrics& m = run->metrics;
    for (const StepMetric& s : m.steps) {
      Worst(settle, std::isfinite(s.settling_s) ? s.settling_s : kInf);
      Worst(overshoot, s.overshoot_pct);
      if (!WithinOvershootBound(s)) overshoot_ok = false;
    }
    for (const BrakeMetric& b : m.brakes) {
      Worst(recovery, std::isfinite(b.recovery_s) ? b.recovery_s : kInf);
      Worst(peak, b.peak_dev);
    }
    for (const SineMetric& s : m.sines) {
      WorstSigned(gain, std::isfinite(s.gain_db) ? s.gain_db : kInf);
      WorstSigned(phase, std::isfinite(s.phase_deg) ? s.phase_deg : kInf);
    }
    Worst(rms, m.rms_error_steady / noise);
    Worst(tv, m.u_tv_per_s);
    Worst(m2, m.motor2_share_headroom);
  }
  v.metrics = {{"settling_s", settle}, {"overshoot_pct", overshoot}, {"rms_noise", rms},
               {"recovery_s", recovery}, {"peak_dev", peak}, {"gain_db", gain}, {"phase_deg", phase},
               {"u_tv", tv}, {"motor2_headroom", m2}};
  // A requirement with nothing to measure (no step, no brake) passes: the scenarios decide coverage.
  const bool ran = v.stop.empty();
  v.pass["R1"] = ran && !(settle >= kSettleMax);
  v.pass["overshoot"] = ran && overshoot_ok;
  v.pass["no_limit_cycle"] = ran && !(rms > kLimitCycleRatio);
  v.pass["R3"] = ran && !(recovery > kRecoveryMax);
  v.pass["R4"] = ran && !(std::abs(gain) > kGainDb) && !(std::abs(phase) > kPhaseDeg);
  v.pass["R5"] = ran && !(m2 > kMotor2Share);
  return v;
}

long RobustnessTicks(const PlantFamily& family, const RobustnessOptions& options) {
  const RigConfigFile rig = LoadRigConfig(options.rig_config, options.overrides);
  long per_plant = 0;
  for (const std::string& f : options.scenarios) per_plant += LoadScenario(f).Ticks(rig.plant.ts);
  if (!options.warm_scenario.empty()) per_plant += LoadScenario(options.warm_scenario).Ticks(rig.plant.ts);
  return per_plant * static_cast<long>(options.controllers.size() * family.plants.size());
}

namespace {

RobustnessOptions WithStatedDelay(const RobustnessOptions& options) {
  RobustnessOptions o = options;
  if (o.stated_delay_ticks > 0) o.overrides.push_back({"plant.command_delay_ticks", std::to_string(o.stated_delay_ticks)});
  return o;
}

}  // namespace

RobustnessResult RunRobustness(const PlantFamily& family_in, const RobustnessOptions& options_in) {
  const RobustnessOptions options = WithStatedDelay(options_in);
  PlantFamily family = family_in;
  for (FamilyPlant& p : family.plants)
    p.emulator.command_delay_ticks += options.stated_delay_ticks + options.unstated_delay_ticks;
  RobustnessResult result;
  for (const std::string& f : options.scenarios) result.scenarios.push_back(LoadScenario(f));
  const RigConfigFile rig = LoadRigConfig(options.rig_config, options.overrides);
  for (const std::string& c : options.controllers) (void)MakeController(c, rig);  // bad names fail here

  std::vector<Job> jobs;
  for (std::size_t p = 0; p < family.plants.size(); ++p)
    for (std::size_t c = 0; c < options.controllers.size(); ++c)
      for (std::size_t s = 0; s < result.scenarios.size(); ++s) jobs.push_back({p, c, s});
  result.runs.resize(jobs.size());

  const long pairs = static_cast<long>(family.plants.size() * options.controllers.size());
  std::vector<std::optional<LearntPlant>> learnt(static_cast<std::size_t>(pairs));
  if (!options.warm_scenario.empty()) {
    const Scenario warm = LoadScenario(options.warm_scenario);
    learnt = WarmUp(family, options, warm);
    result.ticks += warm.Ticks(rig.plant.ts) * pairs;
  }
  ParallelFor(jobs.size(), options, family, [&](std::size_t i, Worker& w) {
    const Job& job = jobs[i];
    const FamilyPlant& plant = family.plants[job.plant];
    if (w.bound_plant != job.plant) {
      w.metrics.step_bound = MakeTimeOptimalBound(plant.emulator, w.setup.plant);
      w.bound_plant = job.plant;
    }
    w.setup.emulator = plant.emulator;
    w.setup.learnt = learnt[job.plant * options.controllers.size() + job.controller];
    const Scenario& sc = result.scenarios[job.scenario];
    const std::unique_ptr<Controller> controller = MakeController(options.controllers[job.controller], w.config);
    const SimulationRun run = Simulate(*controller, w.setup, sc);
    RobustnessRun& out = result.runs[i];
    out.plant = job.plant;
    out.controller = options.controllers[job.controller];
    out.scenario = sc.name;
    out.metrics = ComputeMetrics(run.records, sc, w.metrics);
    out.stop = run.loop.reason;
    out.disturbance_changes = run.disturbance_changes;
    if (options.ticks_done) options.ticks_done->fetch_add(sc.Ticks(w.setup.plant.ts));
  });

  const std::size_t per_controller = result.scenarios.size();
  for (std::size_t p = 0; p < family.plants.size(); ++p)
    for (std::size_t c = 0; c < options.controllers.size(); ++c) {
      std::vector<const RobustnessRun*> runs;
      const std::size_t first = (p * options.controllers.size() + c) * per_controller;
      for (std::size_t s = 0; s < per_controller; ++s) runs.push_back(&result.runs[first + s]);
      result.verdicts.push_back(Judge(p, options.controllers[c], family.plants[p].emulator, runs));
    }
  for (const Scenario& sc : result.scenarios) result.ticks += sc.Ticks(rig.plant.ts) * pairs;
  return result;
}

std::map<std::string, ControllerSummary> Summarize(const RobustnessResult& result) {
  std::map<std::string, std::vector<const RobustnessVerdict*>> by_controller;
  for (const RobustnessVerdict& v : result.verdicts) by_controller[v.controller].push_back(&v);
  std::map<std::string, ControllerSummary> out;
  for (const auto& [name, verdicts] : by_controller) {
    ControllerSummary& s = out[name];
    for (const std::string& r : RequirementNames()) {
      long ok = 0;
      for (const RobustnessVerdict* v : verdicts) ok += v->pass.at(r) ? 1 : 0;
      s.pass_rate[r] = static_cast<double>(ok) / static_cast<double>(verdicts.size());
    }
    for (const std::string& m : RobustnessMetricNames()) {
      const bool is_signed = m == "gain_db" || m == "phase_deg";
      std::vector<double> values;
      double worst = kNaN;
      for (const RobustnessVerdict* v : verdicts) {
        const double x = v->metrics.at(m);
        if (std::isnan(x)) continue;
        values.push_back(is_signed ? std::abs(x) : x);
        if (is_signed) WorstSigned(worst, x);
        else Worst(worst, x);
      }
      double median = kNaN;
      if (!values.empty()) {
        std::sort(values.begin(), values.end());
        const std::size_t n = values.size();
        median = n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
      }
      s.median[m] = median;  // of |.| for gain and phase
      s.worst[m] = worst;
    }
  }
  return out;
}

}  // namespace rigmpc
