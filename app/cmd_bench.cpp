// rigmpc bench: per-tick QP solve time on the closed-loop QP sequence, per horizon and backend.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <cstdint>
#include <fstream>
#include <map>
#include <optional>

#include "command.hpp"
#include "config_search.hpp"
#include "json_out.hpp"
#include "plotting.hpp"
#include "rigmpc/harness/qp_sequence.hpp"
#include "rigmpc/harness/scenario_files.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc::app {
namespace {

struct BenchOptions {
  std::string config;           // found by config_search.hpp when empty
  std::string emulator_config;
  std::vector<int> horizons{10, 20, 50, 100, 200};
  std::vector<std::string> backends{"dense", "ipopt"};
  std::vector<std::string> scenarios;
  std::string json;
  std::string export_qp;
  std::string qp_file;
  std::string plot;
  int passes = 3;
  int ipopt_max_horizon = 200;
  bool floors = true;  // time the matvec and unconstrained floors beside the backends
  std::string inputs_cache;  // directory of recorded tick inputs (sparse only)
};

// The recorded ticks' MPC inputs (what backend sparse replays) in a binary file, so that timing
// the sparse MPC again at a large N does not re-run the condensed closed loops (at N = 1000 they
// take most of a minute). Only the sparse MPC can be timed from such a file.
constexpr std::uint64_t kInputsMagic = 0x31736b6369746d72ULL;  // "rmtick1s"

void WriteTickInputs(const QpSequence& seq, const std::string& path) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  auto put = [&](const auto& v) { f.write(reinterpret_cast<const char*>(&v), sizeof(v)); };
  put(kInputsMagic);
  put(static_cast<std::int64_t>(seq.horizon));
  put(static_cast<std::int64_t>(seq.stage_vars));
  put(static_cast<std::int64_t>(seq.ticks.size()));
  for (const QpSequenceTick& t : seq.ticks) {
    put(t.x0);
    put(t.d);
    put(t.v_prev[0]);
    put(t.v_prev[1]);
    put(static_cast<std::int64_t>(t.reset ? 1 : 0));
    put(t.reset_x0);
    put(static_cast<std::int64_t>(t.r.size()));
    f.write(reinterpret_cast<const char*>(t.r.data()), static_cast<std::streamsize>(t.r.size() * sizeof(double)));
    put(static_cast<std::int64_t>(t.z.size()));
    f.write(reinterpret_cast<const char*>(t.z.data()), static_cast<std::streamsize>(t.z.size() * sizeof(double)));
  }
  if (!f) throw std::runtime_error(path + ": write failed");
}

std::optional<QpSequence> ReadTickInputs(const std::string& path, const SimulationSetup& setup, MpcConfig mpc) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return std::nullopt;
  auto get = [&](auto& v) { f.read(reinterpret_cast<char*>(&v), sizeof(v)); };
  std::uint64_t magic = 0;
  std::int64_t horizon = 0, stage_vars = 0, count = 0;
  get(magic);
  get(horizon);
  get(stage_vars);
  get(count);
  if (!f || magic != kInputsMagic || horizon != mpc.horizon) return std::nullopt;
  QpSequence seq;
  seq.horizon = static_cast<int>(horizon);
  seq.stage_vars = static_cast<int>(stage_vars);
  seq.plant = setup.plant;
  seq.mpc = mpc;
  seq.has_inputs = true;
  seq.ticks.resize(static_cast<std::size_t>(count));
  for (QpSequenceTick& t : seq.ticks) {
    std::int64_t reset = 0, nr = 0, nz = 0;
    get(t.x0);
    get(t.d);
    get(t.v_prev[0]);
    get(t.v_prev[1]);
    get(reset);
    t.reset = reset != 0;
    get(t.reset_x0);
    get(nr);
    t.r.resize(static_cast<std::size_t>(nr));
    f.read(reinterpret_cast<char*>(t.r.data()), static_cast<std::streamsize>(t.r.size() * sizeof(double)));
    get(nz);
    t.z.resize(nz);
    f.read(reinterpret_cast<char*>(t.z.data()), static_cast<std::streamsize>(nz * static_cast<std::int64_t>(sizeof(double))));
  }
  if (!f) throw std::runtime_error(path + ": truncated");
  return seq;
}

// Least-squares slope of log(median) on log(N) over the horizons N >= min_n (NaN with < 2 points).
double FitExponent(const std::vector<SolveTiming>& rows, int min_n) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int k = 0;
  for (const SolveTiming& t : rows) {
    if (t.horizon < min_n || !(t.median_us > 0)) continue;
    const double x = std::log(static_cast<double>(t.horizon)), y = std::log(t.median_us);
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++k;
  }
  if (k < 2) return NAN;
  return (k * sxy - sx * sy) / (k * sxx - sx * sx);
}

// The horizon where `b` becomes faster than `a` on the median: interpolated on log-log between
// the last measured N where a is faster and the first where b is; nullopt when b is never
// faster, the first measured N when b is faster throughout.
std::optional<double> Crossover(const std::vector<SolveTiming>& a, const std::vector<SolveTiming>& b) {
  std::map<int, std::pair<double, double>> both;
  for (const SolveTiming& t : a) both[t.horizon].first = t.median_us;
  for (const SolveTiming& t : b)
    if (both.count(t.horizon)) both[t.horizon].second = t.median_us;
  std::optional<std::pair<int, double>> prev;  // N, log(b / a)
  for (const auto& [n, ab] : both) {
    if (!(ab.first > 0) || !(ab.second > 0)) continue;
    const double r = std::log(ab.second / ab.first);
    if (r < 0) {
      if (!prev) return n;
      const double x0 = std::log(static_cast<double>(prev->first)), x1 = std::log(static_cast<double>(n));
      return std::exp(x0 + (x1 - x0) * prev->second / (prev->second - r));
    }
    prev = std::make_pair(n, r);
  }
  return std::nullopt;
}

void PrintRow(const SolveTiming& t) {
  std::cout << std::left << std::setw(14) << t.backend << std::right << std::setw(6) << t.horizon << std::fixed
            << std::setprecision(2) << std::setw(12) << t.median_us << std::setw(12) << t.p99_us << std::setw(12)
            << t.max_us << std::setw(8) << std::setprecision(0) << t.iterations_median << std::setw(8) << t.ticks
            << std::setw(9) << t.failures << std::scientific << std::setprecision(1) << std::setw(11)
            << t.max_objective_gap << "\n"
            << std::defaultfloat;
}

// Sparse MPC: the median time of the ticks that took 1, 2, 3 ... iterations (the share of the
// ticks in brackets), the most common counts only.
void PrintByIterations(const SolveTiming& t) {
  if (t.by_iterations.empty() || t.ticks <= 0) return;
  if (t.by_iterations.size() == 1 && t.by_iterations.front().iterations == 0) return;  // the floors
  std::cout << "  " << t.backend << " N = " << t.horizon << ", median by iterations:";
  for (const auto& b : t.by_iterations) {
    if (100 * b.ticks < t.ticks) continue;  // under 1 % of the ticks
    std::cout << " " << b.iterations << ": " << std::fixed << std::setprecision(b.median_us < 10 ? 2 : 0)
              << b.median_us << " us (" << std::setprecision(0) << 100.0 * b.ticks / t.ticks << " %);";
  }
  std::cout << std::defaultfloat << "\n";
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<BenchOptions>();
  sub.add_option("--config", opt->config, kConfigHelp);
  sub.add_option("--emulator-config", opt->emulator_config,
                 "emulator parameters (default: emulator.yaml next to the rig config)");
  sub.add_option("--horizons", opt->horizons, "horizons N to time")->delimiter(',')->capture_default_str();
  sub.add_option("--backends", opt->backends, "QP backends (dense, ipopt, ...)")->delimiter(',')->capture_default_str();
  sub.add_option("--scenarios", opt->scenarios,
                 "scenario files of the closed-loop runs (default: the config's scenarios/*.yaml)");
  sub.add_option("--passes", opt->passes, "passes over the sequence; each tick keeps its fastest")->capture_default_str();
  sub.add_option("--json", opt->json, "write the results as JSON to FILE or '-'");
  sub.add_option("--export-qp", opt->export_qp, "write the QP sequence that was timed (first horizon) to FILE");
  sub.add_option("--qp-file", opt->qp_file, "time the QP sequence in FILE instead of recording one");
  sub.add_option("--plot", opt->plot, "write the log-log plot of the median solve time against N to FILE.png");
  sub.add_option("--ipopt-max-horizon", opt->ipopt_max_horizon,
                 "largest N Ipopt is timed at (the condensed QP takes it seconds a solve beyond)")
      ->capture_default_str();
  sub.add_flag("!--no-floors", opt->floors,
               "skip the matvec and unconstrained floors (e.g. to time only --backends sparse at N = 1000)");
  sub.add_option("--inputs-cache", opt->inputs_cache,
                 "directory for the recorded ticks' MPC inputs per N (written when missing, read when present; "
                 "only --backends sparse can be timed from it)");
  sub.footer(
      "Records the MPC's QP at every tick of closed-loop runs of the scenarios on the emulator, then\n"
      "times each backend on that sequence (warm-started as in the loop). Beside them two floors of the\n"
      "same run: one Hessian-vector product (matvec) and the unconstrained solve (unconstrained).\n"
      "Backend sparse times the sparse MPC (SparseMpc::Solve, states as variables, banded KKT) on the\n"
      "recorded ticks' inputs, the others the condensed QP. Ipopt runs on about 200 of the ticks and\n"
      "only up to --ipopt-max-horizon. With two horizons or more: the fitted exponent of each backend\n"
      "(median ~ N^p, least squares on log-log over N >= 100) and the crossover of sparse and dense.\n"
      "Example: rigmpc bench --horizons 10,20,50,100,200,500,1000 --backends dense,sparse,ipopt --plot out/scaling.png");
  return [opt] {
    const ConfigFiles files = ResolveConfig(opt->config, &opt->emulator_config);
    const RigConfigFile rig = LoadRigConfig(opt->config);
    const SimulationSetup setup = LoadSimulationSetup(opt->config, opt->emulator_config);
    const MpcConfig base = ParseMpcConfig(rig.root["mpc"]);
    std::vector<Scenario> scenarios;
    for (const auto& f : opt->scenarios.empty() ? ScenarioFiles(ScenarioAnchor(files), "bench", false) : opt->scenarios)
      scenarios.push_back(LoadScenario(f));
    for (const auto& b : opt->backends)
      if (!QpBackendAvailable(b)) throw std::invalid_argument("--backends: '" + b + "' is not available in this build");
    if (!opt->inputs_cache.empty() && (opt->floors || opt->backends != std::vector<std::string>{"sparse"}))
      throw std::invalid_argument("--inputs-cache times the sparse MPC only: use it with --backends sparse --no-floors");

    nlohmann::json out;
    out["results"] = nlohmann::json::array();
    std::cout << std::left << std::setw(14) << "backend" << std::right << std::setw(6) << "N" << std::setw(12)
              << "median_us" << std::setw(12) << "p99_us" << std::setw(12) << "max_us" << std::setw(8) << "iter"
              << std::setw(8) << "ticks" << std::setw(9) << "failed" << std::setw(11) << "obj_gap" << "\n";
    std::map<std::string, std::vector<SolveTiming>> by_backend;
    std::vector<std::string> skipped;
    auto run_one = [&](const QpSequence& seq) {
      std::vector<std::string> names;
      if (opt->floors) names = {"matvec", "unconstrained"};
      names.insert(names.end(), opt->backends.begin(), opt->backends.end());
      for (const auto& b : names) {
        if (b == "ipopt" && seq.horizon > opt->ipopt_max_horizon) {
          skipped.push_back("ipopt at N = " + std::to_string(seq.horizon));
          continue;
        }
        std::cerr << "\rbench: N = " << seq.horizon << ", " << b << "...        " << std::flush;
        // Ipopt takes milliseconds a QP: one pass over about 200 of the ticks.
        const bool slow = b == "ipopt";
        const int stride = slow ? std::max(1, static_cast<int>(seq.ticks.size()) / 200) : 1;
        const SolveTiming t = TimeBackend(seq, b, slow ? 1 : opt->passes, stride);
        std::cerr << "\r" << std::string(50, ' ') << "\r";
        PrintRow(t);
        PrintByIterations(t);
        by_backend[t.backend].push_back(t);
        out["results"].push_back({{"backend", t.backend}, {"horizon", t.horizon}, {"median_us", t.median_us},
                                  {"p99_us", t.p99_us}, {"max_us", t.max_us},
                                  {"iterations_median", t.iterations_median}, {"ticks", t.ticks},
                                  {"failures", t.failures}, {"max_objective_gap", t.max_objective_gap},
                                  {"form", t.form}});
        if (!t.by_iterations.empty()) {
          nlohmann::json by = nlohmann::json::array();
          for (const auto& count : t.by_iterations)
            by.push_back({{"iterations", count.iterations}, {"ticks", count.ticks}, {"median_us", count.median_us}});
          out["results"].back()["by_iterations"] = by;
        }
      }
    };
    if (!opt->qp_file.empty()) {
      run_one(ReadQpSequence(opt->qp_file));
    } else {
      bool exported = false;
      for (int N : opt->horizons) {
        MpcConfig c = base;
        c.horizon = N;
        const std::string cache =
            opt->inputs_cache.empty() ? "" : opt->inputs_cache + "/inputs_N" + std::to_string(N) + ".bin";
        std::optional<QpSequence> cached;
        if (!cache.empty()) cached = ReadTickInputs(cache, setup, c);
        if (cached) {
          std::cerr << "bench: tick inputs at N = " << N << " from " << cache << "\n";
          run_one(*cached);
          continue;
        }
        std::cerr << "bench: recording the closed-loop QP sequence at N = " << N << "..." << std::flush;
        const QpSequence seq = RecordQpSequence(setup, c, scenarios);
        std::cerr << "\r" << std::string(70, ' ') << "\r";
        if (!cache.empty()) {
          std::filesystem::create_directories(opt->inputs_cache);
          WriteTickInputs(seq, cache);
        }
        if (!opt->export_qp.empty() && !exported) {
          WriteQpSequence(seq, opt->export_qp);
          exported = true;
        }
        run_one(seq);
      }
    }
    if (!skipped.empty()) {
      std::cout << "not timed (--ipopt-max-horizon " << opt->ipopt_max_horizon << "):";
      for (const auto& n : skipped) std::cout << " " << n << ";";
      std::cout << "\n";
    }
    if (by_backend.count("sparse") && by_backend["sparse"].front().form != "sparse MPC")
      std::cout << "sparse: the sparse backend on the condensed QPs (the file holds no tick inputs)\n";
    // Growth exponents and the crossover.
    out["exponents"] = nlohmann::json::object();
    bool any_fit = false;
    for (const auto& [b, rows] : by_backend) {
      const double p = FitExponent(rows, 100);
      if (std::isnan(p)) continue;
      if (!any_fit) std::cout << "fitted exponent of the median (solve time ~ N^p, least squares on log-log, N >= 100):\n";
      any_fit = true;
      std::cout << "  " << std::left << std::setw(14) << b << std::right << std::fixed << std::setprecision(2)
                << p << std::defaultfloat << "\n";
      out["exponents"][b] = p;
    }
    if (by_backend.count("sparse") && by_backend.count("dense")) {
      const auto cross = Crossover(by_backend["dense"], by_backend["sparse"]);
      if (cross) {
        std::cout << "crossover: sparse is faster than dense on the median from N = " << std::fixed
                  << std::setprecision(0) << *cross << std::defaultfloat << " (log-log interpolation)\n";
        out["crossover_horizon"] = *cross;
      } else {
        std::cout << "crossover: dense is faster than sparse on the median at every measured N\n";
        out["crossover_horizon"] = nullptr;
      }
    }
    if (!opt->plot.empty()) {
      std::vector<Series> series;
      for (const auto& [b, rows] : by_backend) {
        Series s{b, {}, {}, "linespoints"};
        for (const SolveTiming& t : rows)
          if (t.median_us > 0) {
            s.x.push_back(std::log10(static_cast<double>(t.horizon)));
            s.y.push_back(std::log10(t.median_us));
          }
        series.push_back(std::move(s));
      }
      std::vector<Series> worst;
      for (const char* b : {"dense", "sparse"}) {
        if (!by_backend.count(b)) continue;
        Series s{std::string(b) + " max", {}, {}, "linespoints"};
        for (const SolveTiming& t : by_backend[b])
          if (t.max_us > 0) {
            s.x.push_back(std::log10(static_cast<double>(t.horizon)));
            s.y.push_back(std::log10(t.max_us));
          }
        worst.push_back(std::move(s));
      }
      std::vector<Panel> panels{{"log10 median solve time [us]", series, "log10 N"}};
      if (!worst.empty()) panels.push_back({"log10 worst tick [us]", worst, "log10 N"});
      PlotPanels(opt->plot, "rigmpc bench: solve time per tick against the horizon N (log-log)", panels,
                 {1100, 380});
      std::cout << "plot: " << opt->plot << "\n";
    }
    WriteJson(out, opt->json);
    return kExitOk;
  };
}

const Registration kRegistration{"bench", "Time the QP backends on the closed-loop QP sequence", &SetUp};

}  // namespace
}  // namespace rigmpc::app
