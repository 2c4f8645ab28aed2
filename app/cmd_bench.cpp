// rigmpc bench: per-tick QP solve time on the closed-loop QP sequence, per horizon and backend.
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "command.hpp"
#include "json_out.hpp"
#include "rigmpc/bench/qp_sequence.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc::app {
namespace {

struct BenchOptions {
  std::string config = "config/rig.yaml";
  std::string emulator_config = "config/emulator.yaml";
  std::vector<int> horizons{10, 20, 50, 100, 200};
  std::vector<std::string> backends{"dense", "ipopt"};
  std::vector<std::string> scenarios;
  std::string json;
  std::string export_qp;
  std::string qp_file;
  int passes = 3;
};

std::vector<std::string> DefaultScenarios() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator("config/scenarios"))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

void PrintRow(const SolveTiming& t) {
  std::cout << std::left << std::setw(14) << t.backend << std::right << std::setw(6) << t.horizon << std::fixed
            << std::setprecision(2) << std::setw(12) << t.median_us << std::setw(12) << t.p99_us << std::setw(12)
            << t.max_us << std::setw(8) << std::setprecision(0) << t.iterations_median << std::setw(8) << t.ticks
            << std::setw(9) << t.failures << std::scientific << std::setprecision(1) << std::setw(11)
            << t.max_objective_gap << "\n"
            << std::defaultfloat;
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<BenchOptions>();
  sub.add_option("--config", opt->config, "rig configuration")->capture_default_str();
  sub.add_option("--emulator-config", opt->emulator_config, "emulator parameters")->capture_default_str();
  sub.add_option("--horizons", opt->horizons, "horizons N to time")->delimiter(',')->capture_default_str();
  sub.add_option("--backends", opt->backends, "QP backends (dense, ipopt, ...)")->delimiter(',')->capture_default_str();
  sub.add_option("--scenarios", opt->scenarios, "scenario files of the closed-loop runs (default: config/scenarios/*.yaml)");
  sub.add_option("--passes", opt->passes, "passes over the sequence; each tick keeps its fastest")->capture_default_str();
  sub.add_option("--json", opt->json, "write the results as JSON to FILE or '-'");
  sub.add_option("--export-qp", opt->export_qp, "write the QP sequence that was timed (first horizon) to FILE");
  sub.add_option("--qp-file", opt->qp_file, "time the QP sequence in FILE instead of recording one");
  sub.footer(
      "Records the MPC's QP at every tick of closed-loop runs of the scenarios on the emulator, then\n"
      "times each backend on that sequence (warm-started as in the loop). Beside them two floors of the\n"
      "same run: one Hessian-vector product (matvec) and the unconstrained solve (unconstrained).\n"
      "Example: rigmpc bench --horizons 20,200 --backends dense,ipopt --json out/bench.json");
  return [opt] {
    const RigConfigFile rig = LoadRigConfig(opt->config);
    const SimulationSetup setup = LoadSimulationSetup(opt->config, opt->emulator_config);
    const MpcConfig base = ParseMpcConfig(rig.root["mpc"]);
    std::vector<Scenario> scenarios;
    for (const auto& f : opt->scenarios.empty() ? DefaultScenarios() : opt->scenarios)
      scenarios.push_back(LoadScenario(f));
    for (const auto& b : opt->backends)
      if (!QpBackendAvailable(b)) throw std::invalid_argument("--backends: '" + b + "' is not available in this build");

    nlohmann::json out;
    out["results"] = nlohmann::json::array();
    std::cout << std::left << std::setw(14) << "backend" << std::right << std::setw(6) << "N" << std::setw(12)
              << "median_us" << std::setw(12) << "p99_us" << std::setw(12) << "max_us" << std::setw(8) << "iter"
              << std::setw(8) << "ticks" << std::setw(9) << "failed" << std::setw(11) << "obj_gap" << "\n";
    auto run_one = [&](const QpSequence& seq) {
      std::vector<std::string> names{"matvec", "unconstrained"};
      names.insert(names.end(), opt->backends.begin(), opt->backends.end());
      for (const auto& b : names) {
        std::cerr << "\rbench: N = " << seq.horizon << ", " << b << "...        " << std::flush;
        // Ipopt takes milliseconds a QP: one pass over about 200 of the ticks.
        const bool slow = b == "ipopt";
        const int stride = slow ? std::max(1, static_cast<int>(seq.ticks.size()) / 200) : 1;
        const SolveTiming t = TimeBackend(seq, b, slow ? 1 : opt->passes, stride);
        std::cerr << "\r" << std::string(50, ' ') << "\r";
        PrintRow(t);
        out["results"].push_back({{"backend", t.backend}, {"horizon", t.horizon}, {"median_us", t.median_us},
                                  {"p99_us", t.p99_us}, {"max_us", t.max_us},
                                  {"iterations_median", t.iterations_median}, {"ticks", t.ticks},
                                  {"failures", t.failures}, {"max_objective_gap", t.max_objective_gap}});
      }
    };
    if (!opt->qp_file.empty()) {
      run_one(ReadQpSequence(opt->qp_file));
    } else {
      bool exported = false;
      for (int N : opt->horizons) {
        MpcConfig c = base;
        c.horizon = N;
        std::cerr << "bench: recording the closed-loop QP sequence at N = " << N << "..." << std::flush;
        const QpSequence seq = RecordQpSequence(setup, c, scenarios);
        std::cerr << "\r" << std::string(70, ' ') << "\r";
        if (!opt->export_qp.empty() && !exported) {
          WriteQpSequence(seq, opt->export_qp);
          exported = true;
        }
        run_one(seq);
      }
    }
    WriteJson(out, opt->json);
    return kExitOk;
  };
}

const Registration kRegistration{"bench", "Time the QP backends on the closed-loop QP sequence", &SetUp};

}  // namespace
}  // namespace rigmpc::app
