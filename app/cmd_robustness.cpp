// rigmpc robustness: every controller on every plant of a family (config/plants/family.yaml) and
// every requirement scenario, in parallel: pass rates of R1-R5, median and worst of each metric per
// controller, where the MPC misses (by knob and step), the plants where a requirement failed,
// OUT/report.json and OUT/distributions.png.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <thread>

#include "attribution_report.hpp"
#include "command.hpp"
#include "config_search.hpp"
#include "json_out.hpp"
#include "metrics_json.hpp"
#include "plotting.hpp"
#include "progress.hpp"
#include "rigmpc/harness/robustness.hpp"
#include "rigmpc/harness/scenario_files.hpp"
#include "rigmpc/control/controller_factory.hpp"

namespace rigmpc::app {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kAttributionKnobs = 3;  // per requirement missed, in the terminal (report.json: all)
constexpr std::size_t kAttributionSteps = 5;

struct RobustnessCliOptions {
  std::string family;           // plants/family.yaml next to the rig config when empty
  int samples{-1};
  long seed{-1};                // the family file's seed when negative
  std::string controllers{"mpc,pi,lqi"};
  std::vector<std::string> scenarios;
  std::string config;           // found by config_search.hpp when empty
  std::vector<std::string> sets;
  int jobs{0};
  int stated_delay{0};
  int unstated_delay{0};
  std::string warm;             // a scenario name or file; empty: every run starts from the config
  std::string out{"out/robustness"};
  std::string json;
  bool no_plots{false};
};

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string Fmt(double v, int precision) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return "inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

int Precision(const std::string& metric) {
  if (metric == "settling_s" || metric == "recovery_s" || metric == "peak_dev") return 3;
  if (metric == "motor2_headroom") return 4;
  return metric == "rms_noise" || metric == "gain_db" ? 2 : 1;
}

const char* RequirementText(const std::string& r) {
  if (r == "R1") return "R1: every step settles < 0.5 s";
  if (r == "overshoot") return "overshoot <= max(2 %, 0.025 V)";
  if (r == "no_limit_cycle") return "no limit cycle: rms <= 1.5 noise";
  if (r == "R3") return "R3: brake recovery <= 0.15 s";
  if (r == "R4") return "R4: 4 Hz within 1 dB, 10 deg";
  return "R5: motor 2 only when needed";
}

std::string KnobText(const PlantKnobs& knobs) {
  std::string s;
  for (const auto& [k, v] : knobs) s += (s.empty() ? "" : " ") + k + "=" + Fmt(v, 3);
  return s;
}

void PrintSummary(const PlantFamily& family, const RobustnessResult& result, const std::vector<std::string>& controllers,
                  std::ostream& os) {
  const auto summary = Summarize(result);
  char line[256];
  os << "\npass rate over " << family.plants.size() << " plants";
  for (const std::string& c : controllers) os << (c == controllers.front() ? ": " : ", ") << c;
  os << "\n";
  std::snprintf(line, sizeof line, "%-36s", "requirement");
  os << line;
  for (const std::string& c : controllers) os << (std::snprintf(line, sizeof line, "%18s", c.c_str()), line);
  os << "\n";
  for (const std::string& r : RequirementNames()) {
    std::snprintf(line, sizeof line, "%-36s", RequirementText(r));
    os << line;
    for (const std::string& c : controllers)
      os << (std::snprintf(line, sizeof line, "%17.0f%%", 100.0 * summary.at(c).pass_rate.at(r)), line);
    os << "\n";
  }
  std::snprintf(line, sizeof line, "\n%-36s", "metric: median / worst over plants");
  os << line;
  for (const std::string& c : controllers) os << (std::snprintf(line, sizeof line, "%18s", c.c_str()), line);
  os << "\n";
  for (const std::string& m : RobustnessMetricNames()) {
    std::snprintf(line, sizeof line, "%-36s", m.c_str());
    os << line;
    for (const std::string& c : controllers) {
      const std::string cell = Fmt(summary.at(c).median.at(m), Precision(m)) + " / " +
                               Fmt(summary.at(c).worst.at(m), Precision(m));
      os << (std::snprintf(line, sizeof line, "%18s", cell.c_str()), line);
    }
    os << "\n";
  }
  os << "(gain_db and phase_deg: median of |.|, worst signed; rms_noise: steady RMS(y - r) / tachometer noise)\n";
}

// The steps of (plant, controller) past the overshoot bound, largest past it first, at most `most`:
// "steps_from_rest 0 -> 1 V at 0.20 s: 5.4 % (0.054 V)".
std::string StepsPastTheBound(const RobustnessResult& result, std::size_t plant, const std::string& controller,
                              std::size_t most) {
  struct Past {
    double volts;
    std::string text;
  };
  std::vector<Past> past;
  for (const RobustnessRun& r : result.runs) {
    if (r.plant != plant || r.controller != controller) continue;
    for (const StepMetric& st : r.metrics.steps) {
      if (WithinOvershootBound(st)) continue;
      double volts = st.overshoot_pct / 100.0 * std::abs(st.to - st.from);
      if (std::isnan(volts)) volts = std::numeric_limits<double>::infinity();  // a total order for the sort
      past.push_back({volts, r.scenario + " " + Fmt(st.from, 1) + " -> " + Fmt(st.to, 1) + " V at " + Fmt(st.t, 2) +
                                 " s: " + Fmt(st.overshoot_pct, 1) + " % (" + Fmt(volts, 3) + " V)"});
    }
  }
  std::sort(past.begin(), past.end(), [](const Past& a, const Past& b) { return a.volts > b.volts; });
  std::string out;
  for (std::size_t i = 0; i < std::min(most, past.size()); ++i) out += (i ? "; " : "") + past[i].text;
  if (past.size() > most) out += "; " + std::to_string(past.size() - most) + " more";
  return out;
}

void PrintFailures(const PlantFamily& family, const RobustnessResult& result, const std::string& controller,
                   std::ostream& os) {
  long failed = 0;
  for (const RobustnessVerdict& v : result.verdicts) {
    if (v.controller != controller) continue;
    std::string which;
    for (const std::string& r : RequirementNames())
      if (!v.pass.at(r)) which += (which.empty() ? "" : ",") + r;
    if (which.empty()) continue;
    if (failed++ == 0) os << "\nplants where " << controller << " failed a requirement:\n";
    const FamilyPlant& p = family.plants[v.plant];
    os << "  " << p.name << ": " << which << (v.stop.empty() ? "" : " (safe stop: " + v.stop + ")")
       << "  settling " << Fmt(v.metrics.at("settling_s"), 3) << " s, overshoot "
       << Fmt(v.metrics.at("overshoot_pct"), 1) << " %, rms/noise " << Fmt(v.metrics.at("rms_noise"), 2)
       << ", recovery " << Fmt(v.metrics.at("recovery_s"), 3) << " s, 4 Hz " << Fmt(v.metrics.at("gain_db"), 2)
       << " dB " << Fmt(v.metrics.at("phase_deg"), 1) << " deg, m2 " << Fmt(v.metrics.at("motor2_headroom"), 4)
       << "\n    " << KnobText(p.knobs) << "\n";
    if (!v.pass.at("overshoot") && v.stop.empty())
      os << "    past the overshoot bound: " << StepsPastTheBound(result, v.plant, controller, 3) << "\n";
  }
  if (failed == 0) os << "\n" << controller << " met every requirement on every plant\n";
}

nlohmann::json ReportJson(const PlantFamily& family, const RobustnessResult& result, const std::string& warm,
                          const std::map<std::string, FailureAttribution>& attributions) {
  nlohmann::json plants = nlohmann::json::array(), runs = nlohmann::json::array(),
                 verdicts = nlohmann::json::array(), summary = nlohmann::json::object();
  for (const FamilyPlant& p : family.plants) plants.push_back({{"name", p.name}, {"description", p.description}, {"params", p.knobs}});
  for (const RobustnessRun& r : result.runs)
    runs.push_back({{"plant", family.plants[r.plant].name}, {"controller", r.controller}, {"scenario", r.scenario},
                    {"metrics", MetricsJson(r.metrics)}, {"stop", ToString(r.stop)},
                    {"disturbance_changes", r.disturbance_changes}});
  for (const RobustnessVerdict& v : result.verdicts) {
    nlohmann::json m = nlohmann::json::object();
    for (const auto& [k, x] : v.metrics) m[k] = Num(x);
    verdicts.push_back({{"plant", family.plants[v.plant].name}, {"controller", v.controller}, {"metrics", m},
                        {"pass", v.pass}, {"stop", v.stop}});
  }
  for (const auto& [c, s] : Summarize(result)) {
    nlohmann::json& js = summary[c];
    for (const auto& [r, rate] : s.pass_rate) js[r] = rate;
    for (const auto& [m, x] : s.median) js["median"][m] = Num(x);
    for (const auto& [m, x] : s.worst) js["worst"][m] = Num(x);
  }
  nlohmann::json attribution = nlohmann::json::object();
  for (const auto& [c, a] : attributions) attribution[c] = AttributionJson(a);
  return {{"seed", family.seed}, {"warm", warm},         {"plants", plants},   {"runs", runs},
          {"verdicts", verdicts}, {"summary", summary}, {"attribution", attribution}};
}

// One panel per metric: each controller's values over the plants, sorted (an empirical distribution:
// the value at x is the one that fraction x of the plants stays under), with the requirement's bound.
void PlotDistributions(const RobustnessResult& result, const std::vector<std::string>& controllers,
                       const std::string& path) {
  const std::map<std::string, double> bounds{{"settling_s", 0.5},  {"overshoot_pct", 2.0}, {"rms_noise", 1.5},
                                             {"recovery_s", 0.15}, {"gain_db", 1.0},       {"phase_deg", 10.0}};
  std::vector<Panel> panels;
  for (const std::string& m : RobustnessMetricNames()) {
    const bool is_signed = m == "gain_db" || m == "phase_deg";
    Panel panel{(is_signed ? "|" + m + "|" : m), {}, "fraction of plants"};
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      std::vector<double> values;
      for (const RobustnessVerdict& v : result.verdicts)
        if (v.controller == controllers[c] && std::isfinite(v.metrics.at(m)))
          values.push_back(is_signed ? std::abs(v.metrics.at(m)) : v.metrics.at(m));
      std::sort(values.begin(), values.end());
      Series s{controllers[c], {}, {}, "linespoints pt 7 ps 0.5 lc " + std::to_string(c + 1)};
      for (std::size_t i = 0; i < values.size(); ++i) {
        s.x.push_back(values.size() > 1 ? static_cast<double>(i) / static_cast<double>(values.size() - 1) : 1.0);
        s.y.push_back(values[i]);
      }
      panel.series.push_back(std::move(s));
    }
    if (const auto b = bounds.find(m); b != bounds.end())
      panel.series.push_back({"requirement", {0.0, 1.0}, {b->second, b->second}, "lines dt 2 lw 2 lc 'red'"});
    panels.push_back(std::move(panel));
  }
  PlotPanels(path, "rigmpc robustness: each metric over the plant family (sorted per controller)", panels,
             {1100, 230});
}

int Run(RobustnessCliOptions opt) {
  const ConfigFiles files = ResolveConfig(opt.config);
  opt.family = Companion(files, opt.family, "plants/family.yaml");
  PlantFamily family = LoadPlantFamily(opt.family, opt.samples, opt.seed);
  RobustnessOptions ro;
  ro.rig_config = opt.config;
  for (const std::string& s : opt.sets) ro.overrides.push_back(ParseConfigOverride(s));
  ro.controllers = SplitList(opt.controllers);
  if (ro.controllers.empty()) throw std::invalid_argument("robustness: --controllers is empty");
  ro.scenarios = opt.scenarios.empty() ? ScenarioFiles(ScenarioAnchor(files), "robustness", true) : opt.scenarios;
  const unsigned cores = std::max(std::thread::hardware_concurrency(), 1u);
  ro.stated_delay_ticks = opt.stated_delay;
  ro.unstated_delay_ticks = opt.unstated_delay;
  if (!opt.warm.empty()) ro.warm_scenario = FindScenario(files, opt.warm);
  ro.jobs = opt.jobs > 0 ? opt.jobs : static_cast<int>(cores);
  std::atomic<long> done{0};
  ro.ticks_done = &done;
  const long total = RobustnessTicks(family, ro);
  std::cerr << "robustness: " << family.plants.size() << " plants (samples drawn with seed " << family.seed
            << ") x " << ro.controllers.size() << " controllers x "
            << ro.scenarios.size() << " scenarios on " << ro.jobs << " threads"
            << (ro.warm_scenario.empty() ? "" : ", each warm from " + ro.warm_scenario) << "\n";

  Progress progress(total, "robustness");
  const auto t0 = std::chrono::steady_clock::now();
  RobustnessResult result;
  std::exception_ptr error;
  std::atomic<bool> finished{false};
  std::thread runner([&] {
    try {
      result = RunRobustness(family, ro);
    } catch (...) {
      error = std::current_exception();
    }
    finished = true;
  });
  while (!finished.load()) {
    progress.Update(done.load(), "plants x controllers x scenarios");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  runner.join();
  if (error) std::rethrow_exception(error);
  progress.Done(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), result.ticks);

  PrintSummary(family, result, ro.controllers, std::cout);
  std::map<std::string, FailureAttribution> attributions;
  for (const std::string& c : ro.controllers) attributions[c] = AttributeFailures(family, result, c);
  for (const std::string& c : ro.controllers)
    if (c == "mpc" || ro.controllers.size() == 1) {
      PrintAttribution(attributions.at(c), c, kAttributionKnobs, kAttributionSteps, std::cout);
      PrintFailures(family, result, c, std::cout);
    }
  fs::create_directories(opt.out);
  const std::string json = opt.json.empty() ? (fs::path(opt.out) / "report.json").string() : opt.json;
  WriteJson(ReportJson(family, result, ro.warm_scenario, attributions), json);
  std::cout << "\nwrote " << json;
  if (!opt.no_plots) {
    const std::string png = (fs::path(opt.out) / "distributions.png").string();
    PlotDistributions(result, ro.controllers, png);
    std::cout << " and " << png;
  }
  std::cout << "\n";
  return kExitOk;
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<RobustnessCliOptions>();
  sub.add_option("--family", opt->family,
                 "plant family file (model/plant_family.hpp; default: plants/family.yaml next to the rig config)");
  sub.add_option("--samples", opt->samples, "sampled plants (default: the family file's count; 0: corners only)");
  sub.add_option("--seed", opt->seed,
                 "draw the samples with this seed instead of the family file's (another draw of the same ranges; "
                 "replay one with `rigmpc run --family-seed`)")
      ->check(CLI::Range(0L, 2147483647L));
  sub.add_option("--controllers", opt->controllers, "comma-separated controllers")->capture_default_str();
  sub.add_option("--scenarios", opt->scenarios, "scenario files (default: the requirement scenarios next to --config)");
  sub.add_option("--config", opt->config, kConfigHelp);
  sub.add_option("--set", opt->sets, "KEY=VALUE: override one config value (repeatable)");
  sub.add_option("--jobs", opt->jobs, "threads (default: one per core)");
  sub.add_option("--unstated-delay", opt->unstated_delay,
                 "ticks of command delay added to every plant and not stated (the estimator has to learn it)")
      ->check(CLI::Range(0, 2));
  sub.add_option("--stated-delay", opt->stated_delay,
                 "ticks of command delay added to every plant and stated in the rig config (predicted through)")
      ->check(CLI::Range(0, 8));
  CLI::Option* warm = sub.add_option("--warm", opt->warm,
                 "warm start: each controller first runs this scenario (demo without a value) on each plant, and "
                 "every scenario starts from what the estimator learnt there, as `rigmpc run --learnt` does from "
                 "run to run on a rig")
      ->expected(0, 1);
  sub.add_option("--out", opt->out, "output directory: report.json, distributions.png")->capture_default_str();
  sub.add_option("--json", opt->json, "the report (default OUT/report.json; - for stdout)");
  sub.add_flag("--no-plots", opt->no_plots, "skip distributions.png");
  sub.footer(
      "Each controller runs with the shipped tuning on every plant of the family: the named corner plants\n"
      "and the seeded samples (config/plants/family.yaml: gains, time constants, friction per drive or on\n"
      "the shaft, stiction, an unstated command delay, tachometer noise, the back-EMF limit, the brake law).\n"
      "The metrics and requirements per plant are those of `rigmpc compare` (control/metrics.hpp); R5 counts\n"
      "motor 2 only where |u1| < 2.3 V. After the summary, \"where mpc misses\": each requirement's pass rate\n"
      "over the plants grouped by the knobs most tied to it (chi-square), and the steps past the overshoot\n"
      "bound on the most plants (report.json: \"attribution\"). Example:\n"
      "  rigmpc robustness --samples 10 --controllers mpc,lqi --out out/rob\n"
      "  rigmpc robustness --stated-delay 2   # every plant 2 ticks slower, and the config says so\n"
      "  rigmpc robustness --warm             # the second run on each plant: what the first learnt kept");
  return [opt, warm] {
    if (warm->count() > 0 && opt->warm.empty()) opt->warm = "demo";
    return Run(*opt);
  };
}

const Registration kRegistration{"robustness", "Run the controllers on a family of plants and measure R1-R5 on each",
                                 &SetUp};

}  // namespace
}  // namespace rigmpc::app
