#include "experiment_runner.hpp"

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "plant_factory.hpp"
#include "progress_bar.hpp"
#include "rigmpc/control/open_loop.hpp"

namespace rigmpc::app {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnExperimentSignal(int) { g_stop.store(true); }

// SIGINT and SIGTERM request the safe stop while an experiment runs.
struct SignalScope {
  SignalScope() {
    g_stop.store(false);
    std::signal(SIGINT, OnExperimentSignal);
    std::signal(SIGTERM, OnExperimentSignal);
  }
  ~SignalScope() {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  }
};

}  // namespace

ExperimentRunner::ExperimentRunner(const RigConfigFile& rig, const SimulationSetup& setup, std::string plant,
                                   ClockMode clock, std::string out)
    : rig_(rig), setup_(setup), plant_(std::move(plant)), clock_(clock), out_(std::move(out)) {
  RigEmulator probe(setup_.emulator, setup_.plant.ts);
  plant_name_ = MakePlant(plant_, rig_, &probe, clock_)->name();  // a bad spec fails here, before any motion
}

IdentLog ExperimentRunner::Run(const Scenario& scenario) {
  const double ts = setup_.plant.ts;
  RigEmulator emulator(setup_.emulator, ts);  // used by --plant emulator only: from rest, the config's seed
  std::unique_ptr<Plant> plant = MakePlant(plant_, rig_, &emulator, clock_);
  if (clock_ == ClockMode::kRealtime && !realtime_requested_) {
    for (const std::string& w : RequestRealtime(-1, 80)) std::cerr << "rigmpc: warning: " << w << "\n";
    realtime_requested_ = true;
  }
  IdentLogSink sink(static_cast<std::size_t>(scenario.Ticks(ts)) + 16);
  ProgressBar progress(scenario.name, scenario.Ticks(ts), ts);
  LoopOptions lo;
  lo.clock = clock_;
  lo.stop_request = &g_stop;
  lo.status = &progress;
  LoopResult result;
  {
    SignalScope signals;
    result = RunOpenLoop(*plant, scenario, OpenLoopSetup{setup_.plant, setup_.estimator, setup_.supervisor}, lo, sink);
  }
  progress.Finish();

  std::filesystem::create_directories(out_);
  last_csv_ = (std::filesystem::path(out_) / (scenario.name + ".csv")).string();
  if (sink.log().size() > 0) WriteIdentLog(sink.log(), last_csv_);
  if (IsFault(result.reason))
    throw std::runtime_error(scenario.name + " on " + plant->name() + ": safe stop at t = " +
                             std::to_string(static_cast<double>(result.ticks) * ts) + " s: " + result.message +
                             (sink.log().size() > 0 ? " (log so far: " + last_csv_ + ")" : ""));
  return sink.log();
}

}  // namespace rigmpc::app
