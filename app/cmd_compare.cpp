// rigmpc compare: every controller on every scenario, measured with the metrics of docs/design.md
// (control/metrics.hpp): a table on the terminal, DIR/report.json, one PNG per scenario overlaying
// the controllers and DIR/summary.png.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>

#include "command.hpp"
#include "config_search.hpp"
#include "json_out.hpp"
#include "metrics_json.hpp"
#include "plant_factory.hpp"
#include "plotting.hpp"
#include "progress.hpp"
#include "rigmpc/harness/scenario_files.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/metrics.hpp"
#include "rigmpc/control/time_optimal.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"

namespace rigmpc::app {
namespace {

namespace fs = std::filesystem;

struct CompareOptions {
  std::string controllers;
  std::vector<std::string> scenarios;
  std::string config;           // found by config_search.hpp when empty
  std::vector<std::string> sets;   // --set KEY=VALUE overrides of the config
  std::string emulator_config;
  std::string plant = "emulator";
  std::string clock = "lockstep";
  std::string out = "out/compare";
  bool no_plots = false;
};

struct RunResult {
  std::string controller;
  SimulationRun run;
  RunMetrics metrics;
};

struct ScenarioResult {
  Scenario scenario;
  std::vector<RunResult> runs;
};

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// ---- One run ----------------------------------------------------------------------------------

// Updates the progress bar from the loop thread every 100 ticks (only for plants that take time).
class ProgressListener final : public StatusListener {
 public:
  ProgressListener(Progress& p, long base, std::string what) : p_(p), base_(base), what_(std::move(what)) {}
  void OnTick(long k, const TickRecord&, long) noexcept override {
    if (k % 100 == 0) p_.Update(base_ + k, what_);
  }

 private:
  Progress& p_;
  long base_;
  std::string what_;
};

// The emulator in process with the fast clock (Simulate), or any other plant through the tick
// loop with `clock` (lockstep for udp: with `rigmpc emulate`, realtime for a rig on CAN).
SimulationRun RunScenario(Controller& controller, const SimulationSetup& setup, const RigConfigFile& rig,
                          const Scenario& sc, const CompareOptions& opt, StatusListener* status) {
  if (opt.plant == "emulator") return Simulate(controller, setup, sc);
  const ClockMode clock = ParseClockMode(opt.clock);
  std::unique_ptr<Plant> plant = MakePlant(opt.plant, rig, nullptr, clock);
  ClosedLoop loop(setup.plant, setup.estimator, setup.supervisor, controller);
  VectorSink sink(static_cast<std::size_t>(sc.Ticks(setup.plant.ts)) + 2000);
  LoopOptions lo;
  lo.clock = clock;
  lo.status = status;
  SimulationRun run;
  run.loop = loop.Run(*plant, sc, lo, sink);
  run.records = sink.records();
  return run;
}

// ---- The table ---------------------------------------------------------------------------------

std::string Fmt(double v, int precision = 2) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

struct Row {
  double settle_max{NAN}, ratio_mean{NAN}, overshoot_max{NAN}, recovery_max{NAN}, peak_dev_max{NAN};
  double gain_db{NAN}, phase_deg{NAN};   // the worst sine (largest |gain|)
  int steps{}, unsettled{}, r1_ok{}, brakes{}, unrecovered{};
};

Row Summarize(const RunMetrics& m) {
  Row row;
  double ratio_sum = 0.0;
  int ratios = 0;
  for (const StepMetric& s : m.steps) {
    ++row.steps;
    if (!std::isfinite(s.settling_s)) {
      ++row.unsettled;
    } else {
      row.settle_max = std::isfinite(row.settle_max) ? std::max(row.settle_max, s.settling_s) : s.settling_s;
      if (s.settling_s < 0.5) ++row.r1_ok;
    }
    if (std::isfinite(s.settling_ratio)) {
      ratio_sum += s.settling_ratio;
      ++ratios;
    }
    if (std::isfinite(s.overshoot_pct))
      row.overshoot_max = std::isfinite(row.overshoot_max) ? std::max(row.overshoot_max, s.overshoot_pct) : s.overshoot_pct;
  }
  if (ratios > 0) row.ratio_mean = ratio_sum / ratios;
  for (const BrakeMetric& b : m.brakes) {
    ++row.brakes;
    if (!std::isfinite(b.recovery_s)) ++row.unrecovered;
    else row.recovery_max = std::isfinite(row.recovery_max) ? std::max(row.recovery_max, b.recovery_s) : b.recovery_s;
    row.peak_dev_max = std::isfinite(row.peak_dev_max) ? std::max(row.peak_dev_max, b.peak_dev) : b.peak_dev;
  }
  for (const SineMetric& s : m.sines)
    if (std::isfinite(s.gain_db) && !(std::abs(s.gain_db) <= std::abs(row.gain_db))) {
      row.gain_db = s.gain_db;
      row.phase_deg = s.phase_deg;
    }
  return row;
}

void PrintTable(const std::vector<ScenarioResult>& results, std::ostream& os) {
  char line[512];
  std::snprintf(line, sizeof line, "%-11s %8s %6s %6s %6s %8s %7s %7s %7s %7s %7s %6s %s\n", "controller", "settle_s",
                "ratio", "R1", "os_%", "recov_s", "peak_V", "4Hz_dB", "4Hz_deg", "rms_V", "TV_V/s", "m2", "stop");
  for (const ScenarioResult& sr : results) {
    os << "\n" << sr.scenario.name;
    if (!sr.scenario.description.empty()) os << ": " << sr.scenario.description;
    os << "\n" << line;
    for (const RunResult& rr : sr.runs) {
      const Row r = Summarize(rr.metrics);
      std::string settle = Fmt(r.settle_max);
      if (r.unsettled > 0) settle += "+" + std::to_string(r.unsettled) + "ns";
      std::string recov = Fmt(r.recovery_max);
      if (r.unrecovered > 0) recov += "+" + std::to_string(r.unrecovered) + "nr";
      const std::string r1 = r.steps ? std::to_string(r.r1_ok) + "/" + std::to_string(r.steps) : "-";
      const std::string stop = rr.run.loop.reason == StopReason::kScenarioEnd ? "" : ToString(rr.run.loop.reason);
      char buf[512];
      std::snprintf(buf, sizeof buf, "%-11s %8s %6s %6s %6s %8s %7s %7s %7s %7s %7s %6s %s\n", rr.controller.c_str(),
                    r.steps ? settle.c_str() : "-", Fmt(r.ratio_mean, 1).c_str(), r1.c_str(),
                    Fmt(r.overshoot_max, 1).c_str(), r.brakes ? recov.c_str() : "-", Fmt(r.peak_dev_max).c_str(),
                    Fmt(r.gain_db).c_str(), Fmt(r.phase_deg, 1).c_str(), Fmt(rr.metrics.rms_error_steady, 3).c_str(),
                    Fmt(rr.metrics.u_tv_per_s, 1).c_str(), Fmt(rr.metrics.motor2_share_steady).c_str(), stop.c_str());
      os << buf;
    }
  }
  os << "\nsettle_s: worst settling time of the scenario's steps (+N ns: steps that did not settle); ratio: mean\n"
        "settling / time-optimal bound; R1: steps settled in < 0.5 s; os_%: worst overshoot; recov_s, peak_V: worst\n"
        "brake recovery and peak |y - r|; 4Hz: the sine furthest from 0 dB; rms_V, TV_V/s, m2: steady windows.\n";
}

// ---- Plots -------------------------------------------------------------------------------------

std::string Style(std::size_t i) { return "lines lw 1.2 lc " + std::to_string(i + 1); }

void PlotScenario(const ScenarioResult& sr, const std::string& path) {
  Panel speed{"speed [V]", {}}, u1{"u1 [V]", {}}, u2{"u2 [V]", {}};
  for (std::size_t i = 0; i < sr.runs.size(); ++i) {
    const auto& recs = sr.runs[i].run.records;
    Series y{sr.runs[i].controller, {}, {}, Style(i)}, a{sr.runs[i].controller, {}, {}, Style(i)},
        b{sr.runs[i].controller, {}, {}, Style(i)};
    for (const TickRecord& r : recs) {
      if (r.t >= sr.scenario.duration) break;
      y.x.push_back(r.t);
      y.y.push_back(r.y);
      a.x.push_back(r.t);
      a.y.push_back(r.u1);
      b.x.push_back(r.t);
      b.y.push_back(r.u2);
    }
    if (i == 0) {
      Series ref{"reference", {}, {}, "lines lw 2 dt 2 lc 'black'"}, brake{"brake", {}, {}, "lines lw 1 lc 'gray'"};
      for (const TickRecord& r : recs) {
        if (r.t >= sr.scenario.duration) break;
        ref.x.push_back(r.t);
        ref.y.push_back(r.r);
        brake.x.push_back(r.t);
        brake.y.push_back(r.brake);
      }
      speed.series.push_back(std::move(ref));
      u1.series.push_back(std::move(brake));
    }
    speed.series.push_back(std::move(y));
    u1.series.push_back(std::move(a));
    u2.series.push_back(std::move(b));
  }
  const std::string title = sr.scenario.name + (sr.scenario.description.empty() ? "" : ": " + sr.scenario.description);
  PlotPanels(path, title, {speed, u1, u2});
}

void PlotSummary(const std::vector<ScenarioResult>& results, const std::vector<std::string>& controllers,
                 const std::string& path) {
  Panel settle{"settling [s]", {}, "step # (all scenarios, in order)"};
  Panel recov{"brake recovery [s]", {}, "brake event #"};
  Panel peak{"brake peak |y - r| [V]", {}, "brake event #"};
  Panel gain{"4 Hz gain [dB]", {}, "sine #"};
  Panel phase{"4 Hz phase [deg]", {}, "sine #"};
  Panel tv{"u total variation [V/s], steady", {}, "scenario #"};
  Series bound{"time-optimal bound", {}, {}, "linespoints lw 2 pt 6 lc 'black'"};
  Series r1{"R1: 0.5 s", {}, {}, "lines dt 2 lc 'red'"};
  for (std::size_t c = 0; c < controllers.size(); ++c) {
    const std::string st = "linespoints pt 7 ps 0.8 lc " + std::to_string(c + 1);
    Series s{controllers[c], {}, {}, st}, rv{controllers[c], {}, {}, st}, pk{controllers[c], {}, {}, st},
        g{controllers[c], {}, {}, st}, ph{controllers[c], {}, {}, st}, t{controllers[c], {}, {}, st};
    double ns = 0, nb = 0, nsn = 0, nsc = 0;
    for (const ScenarioResult& sr : results) {
      const RunResult& rr = sr.runs[c];
      for (const StepMetric& m : rr.metrics.steps) {
        s.x.push_back(ns);
        s.y.push_back(m.settling_s);
        if (c == 0) {
          bound.x.push_back(ns);
          bound.y.push_back(m.bound_s);
          r1.x.push_back(ns);
          r1.y.push_back(0.5);
        }
        ++ns;
      }
      for (const BrakeMetric& m : rr.metrics.brakes) {
        rv.x.push_back(nb);
        rv.y.push_back(m.recovery_s);
        pk.x.push_back(nb);
        pk.y.push_back(m.peak_dev);
        ++nb;
      }
      for (const SineMetric& m : rr.metrics.sines) {
        g.x.push_back(nsn);
        g.y.push_back(m.gain_db);
        ph.x.push_back(nsn);
        ph.y.push_back(m.phase_deg);
        ++nsn;
      }
      t.x.push_back(nsc);
      t.y.push_back(rr.metrics.u_tv_per_s);
      ++nsc;
    }
    settle.series.push_back(std::move(s));
    recov.series.push_back(std::move(rv));
    peak.series.push_back(std::move(pk));
    gain.series.push_back(std::move(g));
    phase.series.push_back(std::move(ph));
    tv.series.push_back(std::move(t));
  }
  settle.series.push_back(std::move(bound));
  settle.series.push_back(std::move(r1));
  PlotPanels(path, "rigmpc compare: the metrics of every scenario", {settle, recov, peak, gain, phase, tv},
             {1400, 260});
}

// ---- The command -------------------------------------------------------------------------------

int Run(CompareOptions opt) {
  const ConfigFiles files = ResolveConfig(opt.config, &opt.emulator_config);
  if (opt.plant != "emulator") (void)ParseClockMode(opt.clock);
  std::vector<ConfigOverride> overrides;
  for (const std::string& s : opt.sets) overrides.push_back(ParseConfigOverride(s));
  const RigConfigFile rig = LoadRigConfig(opt.config, overrides);
  const SimulationSetup setup = LoadSimulationSetup(rig, opt.emulator_config);
  const std::vector<std::string> controllers = opt.controllers.empty() ? ControllerNames() : SplitList(opt.controllers);
  if (controllers.empty()) throw std::invalid_argument("compare: --controllers is empty");
  for (const std::string& c : controllers) (void)MakeController(c, rig);  // bad names and sections fail now

  std::vector<ScenarioResult> results;
  if (opt.scenarios.empty()) opt.scenarios = ScenarioFiles(ScenarioAnchor(files), "compare", false);
  for (const std::string& f : opt.scenarios)
    results.push_back({LoadScenario(f), {}});
  fs::create_directories(opt.out);

  MetricsOptions mo;
  mo.ts = setup.plant.ts;
  mo.step_bound = MakeTimeOptimalBound(setup.emulator, setup.plant);
  long total = 0, done = 0;
  for (const ScenarioResult& sr : results) total += sr.scenario.Ticks(setup.plant.ts) * static_cast<long>(controllers.size());
  Progress progress(total, "compare");
  const auto t0 = std::chrono::steady_clock::now();
  for (ScenarioResult& sr : results) {
    for (const std::string& name : controllers) {
      progress.Update(done, sr.scenario.name + " / " + name);
      const std::unique_ptr<Controller> controller = MakeController(name, rig);
      ProgressListener listener(progress, done, sr.scenario.name + " / " + name);
      RunResult rr{name, RunScenario(*controller, setup, rig, sr.scenario, opt, &listener), {}};
      rr.metrics = ComputeMetrics(rr.run.records, sr.scenario, mo);
      sr.runs.push_back(std::move(rr));
      done += sr.scenario.Ticks(setup.plant.ts);
    }
  }
  progress.Done(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), done);

  nlohmann::json report;
  report["controllers"] = controllers;
  report["plant"] = opt.plant;
  report["scenarios"] = nlohmann::json::object();
  for (const ScenarioResult& sr : results) {
    nlohmann::json& js = report["scenarios"][sr.scenario.name];
    for (const RunResult& rr : sr.runs) {
      js[rr.controller] = MetricsJson(rr.metrics);
      js[rr.controller]["stop"] = ToString(rr.run.loop.reason);
    }
  }
  WriteJson(report, (fs::path(opt.out) / "report.json").string());
  PrintTable(results, std::cout);
  if (!opt.no_plots) {
    for (const ScenarioResult& sr : results) PlotScenario(sr, (fs::path(opt.out) / (sr.scenario.name + ".png")).string());
    PlotSummary(results, controllers, (fs::path(opt.out) / "summary.png").string());
  }
  std::cout << "\nwrote " << (fs::path(opt.out) / "report.json").string()
            << (opt.no_plots ? "" : " and one PNG per scenario plus summary.png") << "\n";
  bool fault = false;
  for (const ScenarioResult& sr : results)
    for (const RunResult& rr : sr.runs) fault = fault || IsFault(rr.run.loop.reason);
  return fault ? kExitRuntimeFault : kExitOk;
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<CompareOptions>();
  std::string known;
  for (const std::string& n : ControllerNames()) known += (known.empty() ? "" : ",") + n;
  sub.add_option("--controllers", opt->controllers, "comma-separated controllers (default: all, " + known + ")");
  sub.add_option("--scenarios", opt->scenarios, "scenario files (default: every *.yaml in the config's scenarios/)");
  sub.add_option("--config", opt->config, kConfigHelp);
  sub.add_option("--set", opt->sets, "KEY=VALUE: override one config value, e.g. --set mpc.horizon=50 (repeatable)");
  sub.add_option("--emulator-config", opt->emulator_config,
                 "emulator configuration (default: emulator.yaml next to the rig config)");
  sub.add_option("--plant", opt->plant, kPlantHelp)->capture_default_str();
  sub.add_option("--clock", opt->clock, "for plants other than the emulator: lockstep or realtime")
      ->capture_default_str();
  sub.add_option("--out", opt->out, "output directory: report.json, SCENARIO.png, summary.png")->capture_default_str();
  sub.add_flag("--no-plots", opt->no_plots, "skip the PNG plots");
  sub.footer(
      "Example: rigmpc compare --controllers pi,lqi --scenarios config/scenarios/steps_large.yaml --out out/cmp\n"
      "         rigmpc compare --plant udp:127.0.0.1:15701,127.0.0.1:15710   # with `rigmpc emulate` as the peer\n"
      "The in-process emulator runs each scenario from rest with the fast clock (the whole default comparison\n"
      "takes a few seconds); other plants run through the tick loop with --clock. Metrics: docs/design.md\n"
      "(control/metrics.hpp); the time-optimal bound comes from the emulator config. Exit 1 if any run\n"
      "ended in a safe stop.");
  return [opt] { return Run(*opt); };
}

const Registration kRegistration{"compare", "Run every controller on every scenario and compare the metrics", &SetUp};

}  // namespace
}  // namespace rigmpc::app
