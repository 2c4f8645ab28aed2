// rigmpc sweep: one controller on the requirement scenarios for every combination of config values
// given by --set KEY=V1,V2,...: what a parameter buys (the metrics) and what it costs (compute time
// per tick), as a table, DIR/sweep.json and DIR/sweep.png.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "command.hpp"
#include "config_search.hpp"
#include "json_out.hpp"
#include "metrics_json.hpp"
#include "rigmpc/harness/percentile.hpp"
#include "plotting.hpp"
#include "rigmpc/harness/scenario_files.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/metrics.hpp"
#include "rigmpc/control/time_optimal.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"

namespace rigmpc::app {
namespace {

namespace fs = std::filesystem;

struct SweepOptions {
  std::vector<std::string> sets;
  std::string controller = "mpc";
  std::vector<std::string> scenarios;
  std::string config;           // found by config_search.hpp when empty
  std::string emulator_config;
  std::string out = "out/sweep";
  double preview_window = 0.1;
  bool no_plots = false;
};

// A --set KEY=V1,V2,... : the values split at commas outside brackets, so that
// "mpc.input_weights=[0.002,0.04],[0.002,0.4]" gives two values.
struct Axis {
  std::string key;
  std::vector<std::string> values;
};

Axis ParseAxis(const std::string& text) {
  const ConfigOverride o = ParseConfigOverride(text);
  Axis axis{o.path, {}};
  int depth = 0;
  std::string cur;
  for (char c : o.value) {
    if (c == '[' || c == '{') ++depth;
    if (c == ']' || c == '}') --depth;
    if (c == ',' && depth == 0) {
      axis.values.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  axis.values.push_back(cur);
  for (const std::string& v : axis.values)
    if (v.empty()) throw std::invalid_argument("--set " + text + ": an empty value");
  return axis;
}

using Variant = std::vector<ConfigOverride>;

std::vector<Variant> Grid(const std::vector<Axis>& axes) {
  std::vector<Variant> grid{{}};
  for (const Axis& a : axes) {
    std::vector<Variant> next;
    for (const Variant& v : grid)
      for (const std::string& value : a.values) {
        Variant w = v;
        w.push_back({a.key, value});
        next.push_back(std::move(w));
      }
    grid = std::move(next);
  }
  return grid;
}

std::string Label(const Variant& v) {
  std::string s;
  for (const ConfigOverride& o : v) s += (s.empty() ? "" : " ") + o.path + "=" + o.value;
  return s.empty() ? "(config as is)" : s;
}

// What one variant did on all scenarios, reduced to the numbers a person compares.
struct SineSummary {
  std::string scenario;
  double offset{}, gain_db{NAN}, phase_deg{NAN};
};
struct VariantResult {
  std::string label;
  Variant overrides;
  std::vector<RunMetrics> metrics;   // per scenario
  double settle_max{NAN}, ratio_mean{NAN}, overshoot_max{NAN};
  int steps{}, settled_fast{}, unsettled{};
  std::vector<SineSummary> sines;    // in scenario order
  double recovery_max{NAN}, brake_peak_max{NAN};
  double rms_steady{NAN}, tv_steady{NAN}, motor2_share{NAN};
  double compute_median_us{NAN}, compute_p99_us{NAN}, compute_max_us{NAN};
  int qp_iter_max{}, cap_hits{}, fallbacks{}, safe_stops{};
};

double MaxNan(double a, double b) { return std::isnan(a) ? b : (std::isnan(b) ? a : std::max(a, b)); }

void Reduce(VariantResult& v, const std::vector<Scenario>& scenarios, const std::vector<SimulationRun>& runs) {
  double ratio_sum = 0, rms_sum = 0, tv_sum = 0, steady_s = 0, m2_sum = 0;
  int ratios = 0;
  std::vector<double> compute;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunMetrics& m = v.metrics[i];
    for (const StepMetric& s : m.steps) {
      ++v.steps;
      if (std::isnan(s.settling_s)) ++v.unsettled;
      else if (s.settling_s < 0.5) ++v.settled_fast;
      v.settle_max = MaxNan(v.settle_max, s.settling_s);
      v.overshoot_max = MaxNan(v.overshoot_max, s.overshoot_pct);
      if (std::isfinite(s.settling_ratio)) {
        ratio_sum += s.settling_ratio;
        ++ratios;
      }
    }
    for (const SineMetric& s : m.sines) v.sines.push_back({scenarios[i].name, s.offset, s.gain_db, s.phase_deg});
    for (const BrakeMetric& b : m.brakes) {
      v.recovery_max = std::isnan(b.recovery_s) ? INFINITY : MaxNan(v.recovery_max, b.recovery_s);
      v.brake_peak_max = MaxNan(v.brake_peak_max, b.peak_dev);
    }
    if (m.steady_s > 0) {  // steady-window metrics weighted by the length of the windows
      rms_sum += m.rms_error_steady * m.rms_error_steady * m.steady_s;
      tv_sum += m.u_tv_per_s * m.steady_s;
      m2_sum += m.motor2_share_steady * m.steady_s;
      steady_s += m.steady_s;
    }
    for (const TickRecord& r : runs[i].records) {
      compute.push_back(r.solve_us);
      v.qp_iter_max = std::max(v.qp_iter_max, r.qp_iter);
      v.cap_hits += r.control_status == static_cast<std::uint8_t>(ControlStatus::kIterationCap);
      v.fallbacks += r.control_status == static_cast<std::uint8_t>(ControlStatus::kFallback);
    }
    v.safe_stops += runs[i].loop.reason != StopReason::kScenarioEnd;
  }
  if (ratios) v.ratio_mean = ratio_sum / ratios;
  if (steady_s > 0) {
    v.rms_steady = std::sqrt(rms_sum / steady_s);
    v.tv_steady = tv_sum / steady_s;
    v.motor2_share = m2_sum / steady_s;
  }
  const double none = std::nan("");
  v.compute_median_us = Percentile(compute, 0.5, none);
  v.compute_p99_us = Percentile(compute, 0.99, none);
  v.compute_max_us = Percentile(compute, 1.0, none);
}

std::string Fmt(double v, int precision = 2) {
  if (std::isinf(v)) return "never";
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

void PrintTable(const std::vector<VariantResult>& results, std::ostream& os) {
  os << "\n";
  std::size_t width = 8;
  for (const VariantResult& v : results) width = std::max(width, v.label.size());
  std::ostringstream head;
  head << std::string(width, ' ') << "  settle_s  ratio     R1   os_%";
  if (!results.empty())
    for (const SineSummary& s : results.front().sines) {
      const std::string name = s.scenario.substr(0, 14);
      head << "  " << name << std::string(14 - name.size(), ' ');
    }
  head << "  recov_s peak_V   rms_V TV_V/s   m2_%  compute_us med/p99/max  iter caps fallb stops";
  os << head.str() << "\n";
  for (const VariantResult& v : results) {
    char buf[160];
    os << v.label << std::string(width - v.label.size(), ' ');
    std::snprintf(buf, sizeof buf, "  %8s %6s %6s %6s", Fmt(v.settle_max, 3).c_str(), Fmt(v.ratio_mean).c_str(),
                  (std::to_string(v.settled_fast) + "/" + std::to_string(v.steps)).c_str(),
                  Fmt(v.overshoot_max, 1).c_str());
    os << buf;
    for (const SineSummary& s : v.sines) {
      std::snprintf(buf, sizeof buf, "  %6s/%-7s", Fmt(s.gain_db).c_str(), Fmt(s.phase_deg, 1).c_str());
      // gain [dB] / phase [deg] of the scenario's sine
      os << buf;
    }
    std::snprintf(buf, sizeof buf, "  %7s %6s %7s %6s %6s  %6s/%6s/%7s  %4d %4d %5d %5d\n", Fmt(v.recovery_max, 3).c_str(),
                  Fmt(v.brake_peak_max, 3).c_str(), Fmt(v.rms_steady, 4).c_str(), Fmt(v.tv_steady, 1).c_str(),
                  Fmt(100 * v.motor2_share, 2).c_str(), Fmt(v.compute_median_us, 1).c_str(),
                  Fmt(v.compute_p99_us, 1).c_str(), Fmt(v.compute_max_us, 0).c_str(), v.qp_iter_max, v.cap_hits,
                  v.fallbacks, v.safe_stops);
    os << buf;
  }
  os << "\nsettle_s: worst settling time of all steps; ratio: mean settling / time-optimal bound; R1: steps\n"
        "settled in < 0.5 s; os_%: worst overshoot; a scenario name: gain [dB] / phase [deg] of its sine; recov_s,\n"
        "peak_V: worst "
        "brake recovery and peak |y - r|; rms_V, TV_V/s, m2_%: steady windows (weighted by length);\n"
        "compute_us: the controller's compute time per tick (fast clock, this machine); iter: most QP\n"
        "iterations in a tick; caps, fallb: ticks at the iteration cap / on the fallback plan; stops: runs\n"
        "that ended in a safe stop.\n";
}

nlohmann::json Json(const VariantResult& v, const std::vector<Scenario>& scenarios) {
  nlohmann::json j;
  j["label"] = v.label;
  j["set"] = nlohmann::json::object();
  for (const ConfigOverride& o : v.overrides) j["set"][o.path] = o.value;
  const auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  j["summary"] = {{"settle_max_s", num(v.settle_max)},   {"settling_ratio_mean", num(v.ratio_mean)},
                  {"overshoot_max_pct", num(v.overshoot_max)}, {"steps", v.steps},
                  {"steps_under_0_5_s", v.settled_fast}, {"recovery_max_s", num(v.recovery_max)},
                  {"brake_peak_max_v", num(v.brake_peak_max)}, {"rms_steady_v", num(v.rms_steady)},
                  {"u_tv_steady_per_s", num(v.tv_steady)}, {"motor2_share_steady", num(v.motor2_share)},
                  {"compute_median_us", num(v.compute_median_us)}, {"compute_p99_us", num(v.compute_p99_us)},
                  {"compute_max_us", num(v.compute_max_us)}, {"qp_iterations_max", v.qp_iter_max},
                  {"iteration_cap_ticks", v.cap_hits}, {"fallback_ticks", v.fallbacks},
                  {"safe_stops", v.safe_stops}};
  for (std::size_t i = 0; i < scenarios.size(); ++i) j["scenarios"][scenarios[i].name] = MetricsJson(v.metrics[i]);
  return j;
}

// One x value per variant: the swept value when the grid has one numeric axis, else its index.
std::vector<double> XValues(const std::vector<VariantResult>& results, std::string& xlabel) {
  std::vector<double> x;
  bool numeric = !results.empty() && results.front().overrides.size() == 1;
  for (const VariantResult& v : results) {
    if (!numeric) break;
    char* end = nullptr;
    const std::string& s = v.overrides.front().value;
    const double d = std::strtod(s.c_str(), &end);
    if (end != s.c_str() + s.size()) numeric = false;
    x.push_back(d);
  }
  if (numeric) {
    xlabel = results.front().overrides.front().path;
    return x;
  }
  x.clear();
  for (std::size_t i = 0; i < results.size(); ++i) x.push_back(static_cast<double>(i));
  xlabel = "variant # (see the table)";
  return x;
}

void Plot(const std::vector<VariantResult>& results, const std::string& path) {
  std::string xlabel;
  const std::vector<double> x = XValues(results, xlabel);
  const std::string st = "linespoints pt 7 ps 1";
  Series settle{"worst settling [s]", x, {}, st}, ratio{"mean settling / bound", x, {}, st};
  Series recov{"worst brake recovery [s]", x, {}, st}, peak{"worst brake peak |y - r| [V]", x, {}, st};
  Series med{"median", x, {}, st}, p99{"p99", x, {}, st};
  Series rms{"rms(y - r), steady windows [V]", x, {}, st}, m2{"motor-2 share, steady windows", x, {}, st};
  std::vector<Series> gains, phases;
  for (std::size_t k = 0; k < results.front().sines.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "%s (%+.0f V)", results.front().sines[k].scenario.c_str(),
                  results.front().sines[k].offset);
    gains.push_back({name, x, {}, st});
    phases.push_back({name, x, {}, st});
  }
  for (const VariantResult& v : results) {
    settle.y.push_back(v.settle_max);
    ratio.y.push_back(v.ratio_mean);
    recov.y.push_back(std::isinf(v.recovery_max) ? NAN : v.recovery_max);
    peak.y.push_back(v.brake_peak_max);
    rms.y.push_back(v.rms_steady);
    m2.y.push_back(v.motor2_share);
    med.y.push_back(v.compute_median_us);
    p99.y.push_back(v.compute_p99_us);
    for (std::size_t k = 0; k < gains.size() && k < v.sines.size(); ++k) {
      gains[k].y.push_back(v.sines[k].gain_db);
      phases[k].y.push_back(v.sines[k].phase_deg);
    }
  }
  PlotPanels(path, "rigmpc sweep: what the parameter buys and what it costs",
             {{"steps", {settle, ratio}, xlabel},
              {"4 Hz gain [dB]", gains, xlabel},
              {"4 Hz phase [deg]", phases, xlabel},
              {"brakes", {recov, peak}, xlabel},
              {"steady", {rms, m2}, xlabel},
              {"compute per tick [us]", {med, p99}, xlabel}},
             {1000, 260});
}

int Run(SweepOptions opt) {
  const ConfigFiles files = ResolveConfig(opt.config, &opt.emulator_config);
  std::vector<Axis> axes;
  for (const std::string& s : opt.sets) axes.push_back(ParseAxis(s));
  const std::vector<Variant> grid = Grid(axes);
  std::vector<Scenario> scenarios;
  if (opt.scenarios.empty()) opt.scenarios = ScenarioFiles(ScenarioAnchor(files), "sweep", true);
  for (const std::string& f : opt.scenarios)
    scenarios.push_back(LoadScenario(f));
  fs::create_directories(opt.out);

  // Every variant's config is loaded and its controller built before any run: a bad value fails now.
  struct Prepared {
    RigConfigFile rig;
    SimulationSetup setup;
  };
  std::vector<Prepared> prepared;
  for (const Variant& v : grid) {
    try {
      RigConfigFile rig = LoadRigConfig(opt.config, v);
      SimulationSetup setup = LoadSimulationSetup(rig, opt.emulator_config);
      (void)MakeController(opt.controller, rig);
      prepared.push_back({std::move(rig), std::move(setup)});
    } catch (const std::exception& e) {
      throw ConfigError("sweep: with --set " + Label(v) + ": " + e.what());
    }
  }

  const bool tty = isatty(STDERR_FILENO) != 0;
  std::vector<VariantResult> results;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const Prepared& p = prepared[i];
    VariantResult v;
    v.label = Label(grid[i]);
    v.overrides = grid[i];
    MetricsOptions mo;
    mo.ts = p.setup.plant.ts;
    mo.step_bound = MakeTimeOptimalBound(p.setup.emulator, p.setup.plant);
    std::vector<SimulationRun> runs;
    for (const Scenario& sc : scenarios) {
      if (tty) std::fprintf(stderr, "\rsweep: %zu/%zu %-40s %-24s", i + 1, grid.size(), v.label.substr(0, 40).c_str(),
                   sc.name.c_str());
      const std::unique_ptr<Controller> controller = MakeController(opt.controller, p.rig);
      // One window definition for every variant: a controller whose preview makes it leave the
      // reference earlier than --preview-window before a step pays for that as tracking error.
      mo.preview_s = opt.preview_window;
      runs.push_back(Simulate(*controller, p.setup, sc));
      v.metrics.push_back(ComputeMetrics(runs.back().records, sc, mo));
    }
    Reduce(v, scenarios, runs);
    results.push_back(std::move(v));
  }
  if (tty) std::fprintf(stderr, "\r%-100s\r", "");

  nlohmann::json report;
  report["controller"] = opt.controller;
  report["scenarios"] = nlohmann::json::array();
  for (const Scenario& sc : scenarios) report["scenarios"].push_back(sc.name);
  report["variants"] = nlohmann::json::array();
  for (const VariantResult& v : results) report["variants"].push_back(Json(v, scenarios));
  WriteJson(report, (fs::path(opt.out) / "sweep.json").string());
  std::cout << opt.controller << " on " << scenarios.size() << " scenarios, " << results.size() << " variants\n";
  PrintTable(results, std::cout);
  if (!opt.no_plots && !results.empty()) Plot(results, (fs::path(opt.out) / "sweep.png").string());
  std::cout << "\nwrote " << (fs::path(opt.out) / "sweep.json").string() << (opt.no_plots ? "" : " and sweep.png")
            << "\n";
  return kExitOk;
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<SweepOptions>();
  sub.add_option("--set", opt->sets,
                 "KEY=V1,V2,...: a config key (dotted path into config/rig.yaml) and the values to try; "
                 "repeat for a grid of every combination")
      ->required();
  sub.add_option("--controller", opt->controller, "the controller to sweep")->capture_default_str();
  sub.add_option("--scenarios", opt->scenarios,
                 "scenario files (default: the requirement scenarios, every *.yaml in the config's scenarios/ but "
                 "demo.yaml)");
  sub.add_option("--config", opt->config, kConfigHelp);
  sub.add_option("--emulator-config", opt->emulator_config,
                 "emulator configuration (default: emulator.yaml next to the rig config)");
  sub.add_option("--out", opt->out, "output directory: sweep.json, sweep.png")->capture_default_str();
  sub.add_option("--preview-window", opt->preview_window,
                 "metric windows end this long [s] before each reference change, for every variant (docs/design.md's "
                 "metrics; larger excuses more anticipation)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 5.0));
  sub.add_flag("--no-plots", opt->no_plots, "skip the PNG plot");
  sub.footer(
      "Examples: rigmpc sweep --set mpc.horizon=10,20,50,100,200\n"
      "          rigmpc sweep --set mpc.motor2_penalty=quadratic,l1 --set mpc.friction_feedforward=true,false\n"
      "          rigmpc sweep --set \"mpc.input_weights=[0.002,0.04],[0.002,0.4]\" --scenarios config/scenarios/steps_large.yaml\n"
      "Every variant runs on the in-process emulator with the fast clock, from rest, on every scenario.\n"
      "A value is YAML (a number, true/false, a word, [a, b]); a key that the config does not know is an\n"
      "error before anything runs.");
  return [opt] { return Run(*opt); };
}

const Registration kRegistration{"sweep", "Run one controller over a grid of config values and compare the metrics",
                                 &SetUp};

}  // namespace
}  // namespace rigmpc::app
