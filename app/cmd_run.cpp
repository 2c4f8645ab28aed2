// rigmpc run: one scenario, one controller, one plant; live status, metrics, log, plot, JSON.
#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <cmath>
#include <iomanip>
#include <iostream>

#include "command.hpp"
#include "config_search.hpp"
#include "format_number.hpp"
#include "json_out.hpp"
#include "live_status.hpp"
#include "run_console.hpp"
#include "run_learnt.hpp"
#include "rigmpc/model/hard_limits.hpp"
#include "metrics_json.hpp"
#include "plant_factory.hpp"
#include "rigmpc/harness/percentile.hpp"
#include "plotting.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/metrics.hpp"
#include "rigmpc/control/open_loop.hpp"
#include "rigmpc/control/time_optimal.hpp"
#include "rigmpc/io/can_plant.hpp"
#include "rigmpc/io/fault_plant.hpp"
#include "rigmpc/io/run_log.hpp"
#include "rigmpc/model/plant_family.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::app {
namespace {

std::atomic<int> g_signals{0};
void OnRunSignal(int) { g_signals.fetch_add(1); }

struct RunOptions {
  std::string config;           // found by config_search.hpp when empty
  std::vector<std::string> sets;   // --set KEY=VALUE overrides of the config
  std::string emulator_config;
  std::string family;           // with family_plant: run on that plant (plants/family.yaml by default)
  std::string family_plant;
  long family_seed{-1};         // the family file's seed when negative
  std::string controller = "mpc";
  bool controller_given = false;   // an open-loop scenario has no controller
  std::string plant = "emulator";
  std::string clock = "realtime";
  std::string scenario = "demo";  // a file, or a name in the config's scenarios/
  std::string log;
  std::string plot;
  std::string json;
  std::string learnt;            // start from it when it exists, write it at the end
  int cpu = -1;
  bool quiet = false;
  bool console = false;          // --console given
  std::string console_address;   // [HOST:]PORT, 127.0.0.1:8080 when empty
  std::string console_token;
  double console_linger = 0.0;
};

// Every record to the CSV logger (when asked) and to memory for the metrics and the plot.
class TeeSink final : public RecordSink {
 public:
  TeeSink(VectorSink& memory, RecordSink* log) : memory_(memory), log_(log) {}
  void Push(const TickRecord& r) noexcept override {
    memory_.Push(r);
    if (log_) log_->Push(r);
  }

 private:
  VectorSink& memory_;
  RecordSink* log_;
};

void PrintMetrics(const RunMetrics& m, std::ostream& os) {
  if (!m.steps.empty()) {
    os << "steps        from -> to      settling [s]   / bound   overshoot [%]\n";
    for (const StepMetric& s : m.steps)
      os << "  t " << std::setw(6) << Num(s.t, 2) << "  " << std::setw(6) << Num(s.from, 2) << " -> " << std::setw(6)
         << Num(s.to, 2) << "   " << std::setw(10) << Num(s.settling_s) << "   " << std::setw(7)
         << Num(s.settling_ratio, 2) << "   " << std::setw(10) << Num(s.overshoot_pct, 2) << "\n";
  }
  if (!m.brakes.empty()) {
    os << "brakes       brake           recovery [s]   peak deviation [V]\n";
    for (const BrakeMetric& b : m.brakes)
      os << "  t " << std::setw(6) << Num(b.t, 2) << "  " << std::setw(6) << Num(b.from, 2) << " -> " << std::setw(6)
         << Num(b.to, 2) << "   " << std::setw(10) << Num(b.recovery_s) << "   " << std::setw(10) << Num(b.peak_dev)
         << "\n";
  }
  if (!m.sines.empty()) {
    os << "sines        offset  freq     gain [dB]   phase [deg]\n";
    for (const SineMetric& s : m.sines)
      os << "  t " << std::setw(6) << Num(s.t, 2) << "  " << std::setw(6) << Num(s.offset, 2) << "  " << std::setw(4)
         << Num(s.freq_hz, 1) << "   " << std::setw(9) << Num(s.gain_db, 2) << "   " << std::setw(9)
         << Num(s.phase_deg, 1) << "\n";
  }
  os << "steady windows " << Num(m.steady_s, 2) << " s: rms(y - r) " << Num(m.rms_error_steady, 4)
     << " V, TV(u) " << Num(m.u_tv_per_s, 2) << " V/s, motor-2 share " << Num(100 * m.motor2_share_steady, 2)
     << " % (overall " << Num(100 * m.motor2_share_overall, 2) << " %)\n";
}

void Plot(const std::string& path, const std::string& title, const std::vector<TickRecord>& recs) {
  Series r{"r", {}, {}}, y{"y (measured)", {}, {}}, yh{"y estimate", {}, {}}, u1{"u1", {}, {}}, u2{"u2", {}, {}},
      br{"brake", {}, {}}, solve{"solve time", {}, {}}, delay{"delay [ticks]", {}, {}},
      fraction{"on the shaft [0-1]", {}, {}}, size{"friction [x config]", {}, {}};
  for (const TickRecord& k : recs) {
    for (Series* s : {&r, &y, &yh, &u1, &u2, &br, &solve, &delay, &fraction, &size}) s->x.push_back(k.t);
    delay.y.push_back(k.delay_hat);
    fraction.y.push_back(k.shaft_fraction_hat);
    size.y.push_back(k.friction_size_hat);
    r.y.push_back(k.r);
    y.y.push_back(k.y);
    yh.y.push_back(k.y_hat);
    u1.y.push_back(k.u1);
    u2.y.push_back(k.u2);
    br.y.push_back(k.brake);
    solve.y.push_back(k.solve_us);
  }
  PlotPanels(path, title,
             {{"speed [V]", {r, y, yh}},
              {"command [V]", {u1, u2, br}},
              {"learnt by the estimator", {delay, fraction, size}},
              {"compute [us]", {solve}}});
}

// What the CAN protocol counted and never applied (docs/io.md, "Threat model").
void PrintIoCounters(const Plant& plant, std::ostream& os) {
  const auto* can = dynamic_cast<const CanProtocolPlant*>(&plant);
  if (can == nullptr) return;
  const CanPlantStats& s = can->stats();
  const TransportStats& t = can->transport().stats();
  os << "io: " << s.fresh << " of " << s.syncs << " samples fresh; ignored: " << t.foreign
     << " datagrams from other senders, " << t.malformed << " malformed, " << t.error_frames
     << " error frames over UDP, " << can->codec_stats().rejected() << " rejected frames, " << s.stale_replies
     << " stale and " << s.early_replies << " early replies, " << s.non_operational_heartbeats
     << " non-operational rig heartbeats\n";
}

// Output files may name a directory that does not exist yet (out/run.png).
void MakeParentDirectory(const std::string& path) {
  if (path.empty() || path == "-") return;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
}

int Run(RunOptions opt) {
  const ConfigFiles files = ResolveConfig(opt.config, &opt.emulator_config);
  opt.scenario = FindScenario(files, opt.scenario);
  opt.family = Companion(files, opt.family, "plants/family.yaml");
  for (const std::string* p : {&opt.log, &opt.plot, &opt.json}) MakeParentDirectory(*p);
  std::vector<ConfigOverride> overrides;
  for (const std::string& s : opt.sets) overrides.push_back(ParseConfigOverride(s));
  const RigConfigFile rig = LoadRigConfig(opt.config, overrides);
  const SimulationSetup setup = opt.family_plant.empty()
                                    ? LoadSimulationSetup(rig, opt.emulator_config)
                                    : LoadSimulationSetup(rig, FamilyPlantEmulator(opt.family, opt.family_plant,
                                                                                   opt.family_seed));
  const Scenario scenario = LoadScenario(opt.scenario, {setup.plant.ts, setup.plant.speed_limit});
  const ClockMode clock = ParseClockMode(opt.clock);
  if (scenario.open_loop && opt.controller_given)
    throw std::invalid_argument("run: " + opt.scenario + " is open loop (u1, u2 are given): no --controller");
  std::unique_ptr<Controller> controller = scenario.open_loop ? std::make_unique<OpenLoopController>(scenario)
                                                              : MakeController(opt.controller, rig);

  RigEmulator emulator(setup.emulator, setup.plant.ts);
  std::unique_ptr<Plant> plant = MakePlant(opt.plant, rig, &emulator, clock);
  if (!scenario.faults.empty()) {  // the scenario's `faults:` (docs/robustness.md)
    FaultPlantOptions fo;
    fo.ts = setup.plant.ts;
    fo.dead_zone = {setup.plant.motors[0].dead_zone, setup.plant.motors[1].dead_zone};
    plant = std::make_unique<OwningFaultPlant>(std::move(plant), scenario.faults, fo);
  }
  ClosedLoop loop(setup.plant, setup.estimator,
                  scenario.open_loop ? OpenLoopSupervisor(setup.supervisor) : setup.supervisor, *controller);
  loop.estimator().set_learnt_prior(ReadLearnt(opt.learnt, setup.plant.ts, std::cerr));

  const long ticks = scenario.Ticks(setup.plant.ts);
  VectorSink memory(static_cast<std::size_t>(ticks) + 2000);
  std::unique_ptr<RunLogger> logger;
  if (!opt.log.empty()) {
    try {  // before the first tick: an unwritable log is a bad option, not a fault after the run
      logger = std::make_unique<RunLogger>(opt.log, LoggerConfigOf(rig.root));
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument(std::string("--log: ") + e.what());
    }
  }
  TeeSink sink(memory, logger.get());

  if (clock == ClockMode::kRealtime)
    for (const std::string& w : RequestRealtime(opt.cpu, 80)) std::cerr << "rigmpc: warning: " << w << "\n";
  std::signal(SIGINT, OnRunSignal);
  std::signal(SIGTERM, OnRunSignal);

  std::cerr << "rigmpc: " << controller->name() << " on " << plant->name() << ", " << scenario.name << " ("
            << scenario.duration << " s, " << opt.clock << " clock)\n";
  LiveStatus status(!opt.quiet && clock != ClockMode::kFast);
  std::unique_ptr<RunConsole> console;
  if (opt.console)
    console = std::make_unique<RunConsole>(opt.console_address, opt.console_token,
                                           std::string(controller->name()) + " on " + plant->name() + ", " + scenario.name,
                                           opt.log, setup.plant.speed_limit, kBrakeCommandMax, &status);
  LoopOptions lo;
  lo.clock = clock;
  lo.signals = &g_signals;
  lo.status = console ? console->listener() : &status;
  lo.operator_input = console ? &console->input() : nullptr;
  lo.truth = opt.plant == "emulator" ? &emulator : nullptr;
  const LoopResult result = loop.Run(*plant, scenario, lo, sink);
  status.Finish();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (logger) logger->Close();

  const std::vector<TickRecord>& recs = memory.records();
  std::vector<TickRecord> in_scenario(recs.begin(), recs.begin() + std::min<long>(ticks, static_cast<long>(recs.size())));
  MetricsOptions mo;
  mo.ts = setup.plant.ts;
  mo.step_bound = MakeTimeOptimalBound(setup.emulator, setup.plant);
  const RunMetrics metrics = ComputeMetrics(in_scenario, scenario, mo);

  std::vector<double> solve;
  for (const TickRecord& r : in_scenario) solve.push_back(r.solve_us);
  const double none = std::nan("");
  const double med = Percentile(solve, 0.5, none), p99 = Percentile(solve, 0.99, none),
               mx = Percentile(solve, 1.0, none);
  if (scenario.open_loop)
    std::cout << "open loop: the scenario's u1 and u2, no reference to measure against (rigmpc identify --log "
                 "fits the steps of the log)\n";
  else
    PrintMetrics(metrics, std::cout);
  std::cout << "ticks " << result.ticks << ", deadline misses " << result.deadline_misses << ", compute median "
            << Num(med, 1) << " us, p99 " << Num(p99, 1) << " us, max " << Num(mx, 1) << " us; "
            << "stopped: " << result.message << "\n";
  PrintIoCounters(*plant, std::cout);
  const SpeedEstimator& est = loop.estimator();
  if (est.config().friction_model && est.config().friction_structure_std > 0)
    std::cout << "friction structure: " << Num(100.0 * est.shaft_fraction(), 0) << " % on the shaft (learnt, std "
              << Num(100.0 * est.shaft_fraction_std(), 0) << " %; plant.friction: "
              << (setup.plant.friction_on_shaft ? "shaft" : "per_drive") << ")\n";
  if (est.config().friction_model && est.config().learn_friction_size)
    std::cout << "friction size: " << Num(100.0 * est.friction_scale(), 0)
              << " % of the config's (learnt: smaller from a disturbance that aids the motion, wider from a "
                 "braking weaker than the dead bands allow)\n";
  if (est.config().command_delay_std > 0)
    std::cout << "command delay: " << Num(est.command_delay(), 2) << " ticks (learnt, std "
              << Num(est.unstated_delay_std(), 2) << "; plant.command_delay_ticks: " << setup.plant.command_delay_ticks
              << ")\n";
  if (est.config().change_threshold > 0) std::cout << "disturbance changes detected: " << est.changes() << "\n";
  WriteLearnt(opt.learnt, est, result.reason, std::cout, std::cerr);
  if (logger)
    std::cout << "log: " << opt.log << " (" << logger->written() << " rows, " << logger->dropped() << " dropped)\n";

  if (!opt.plot.empty()) {
    Plot(opt.plot, std::string(controller->name()) + " on " + scenario.name, recs);
    std::cout << "plot: " << opt.plot << "\n";
  }
  if (!opt.json.empty()) {
    nlohmann::json j;
    j["controller"] = controller->name();
    j["scenario"] = scenario.name;
    j["plant"] = plant->name();
    j["ticks"] = result.ticks;
    j["deadline_misses"] = result.deadline_misses;
    j["solve_us"] = {{"median", med}, {"p99", p99}, {"max", mx}};
    j["stop_reason"] = ToString(result.reason);
    j["metrics"] = MetricsJson(metrics);
    const LearntPlant learnt = est.learnt();  // as --learnt writes it
    j["learnt"] = {{"command_delay_ticks", learnt.command_delay_ticks},
                   {"command_delay_std", learnt.command_delay_std},
                   {"shaft_fraction", learnt.shaft_fraction},
                   {"shaft_fraction_std", learnt.shaft_fraction_std},
                   {"friction_size", learnt.friction_size},
                   {"disturbance_changes", est.changes()}};
    WriteJson(j, opt.json);
  }
  if (console) console->Finish(MetricsJson(metrics).dump(), result.message, opt.console_linger);
  if (IsFault(result.reason)) {
    std::cerr << "rigmpc: safe stop: " << result.message << "\n";
    return kExitRuntimeFault;
  }
  return kExitOk;
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<RunOptions>();
  sub.add_option("--config", opt->config, kConfigHelp);
  sub.add_option("--set", opt->sets, "KEY=VALUE: override one config value, e.g. --set mpc.horizon=50 (repeatable)");
  sub.add_option("--emulator-config", opt->emulator_config,
                 "emulator parameters (default: emulator.yaml next to the rig config)");
  sub.add_option("--family", opt->family,
                 "plant family file for --family-plant (default: plants/family.yaml next to the rig config)");
  sub.add_option("--family-plant", opt->family_plant,
                 "run the emulator as this plant of the family (e.g. corner:weak_slow_delayed, sample:6; "
                 "`rigmpc robustness` lists the ones that fail)");
  sub.add_option("--family-seed", opt->family_seed,
                 "with --family-plant sample:K: the sample of this draw (`rigmpc robustness --seed`), not the file's")
      ->check(CLI::Range(0L, 2147483647L))
      ->needs("--family-plant");
  sub.add_option("--controller", opt->controller, "mpc, pi, pi_report, lqr or lqi")->capture_default_str();
  sub.add_option("--plant", opt->plant, kPlantHelp)->capture_default_str();
  sub.add_option("--clock", opt->clock,
                 "realtime (5 ms ticks), lockstep (the plant paces), fast (as fast as it computes)")
      ->capture_default_str();
  sub.add_option("--scenario", opt->scenario,
                 "scenario file (format: docs/design.md), or the name of one in the config's scenarios/ (steps_large)")
      ->capture_default_str();
  sub.add_option("--log", opt->log, "CSV log, one row per tick");
  sub.add_option("--plot", opt->plot, "PNG: speed and reference, u1 and u2, what the estimator learnt (delay, friction), compute time");
  sub.add_option("--json", opt->json, "run summary and metrics as JSON (FILE or -)");
  sub.add_option("--learnt", opt->learnt,
                 "YAML of what the estimator learnt about the rig (command delay, friction structure and size): "
                 "the run starts from it when it exists and writes it at the end (not after a fault), so the "
                 "next run need not learn it again in its first approach (docs/estimator.md)");
  sub.add_option("--cpu", opt->cpu, "pin the loop to this CPU (realtime clock)");
  sub.add_flag("--quiet", opt->quiet, "no live status line");
  CLI::Option* console = sub.add_option("--console", opt->console_address,
                                        "serve the live console on [HOST:]PORT (127.0.0.1:8080 without a value): "
                                        "scopes, setpoint, brake, pause and stop in a browser (docs/console.md)")
                             ->expected(0, 1);
  sub.add_option("--console-token", opt->console_token,
                 "token every state-changing console request must carry (drawn at random for a non-loopback bind)");
  sub.add_option("--console-linger", opt->console_linger, "keep the console up this long after the run [s]")
      ->check(CLI::Range(0.0, 3600.0));
  sub.footer(
      "Runs the scenario's reference and brake profile through the tick loop: read, supervisor,\n"
      "Kalman update, controller, supervisor limits, write. Ends with the metrics (docs/design.md).\n"
      "Exit status: 0 done, 1 safe stop on a fault, 2 bad usage or config.\n"
      "Examples:\n"
      "  rigmpc run --plot out/run.png                      # the MPC on the emulator, 5 ms realtime\n"
      "  rigmpc run --clock fast --controller lqi --scenario config/scenarios/sine_4hz_pos3.yaml\n"
      "  rigmpc run --clock fast --scenario experiments/step_G1p --log out/g1p.csv  # open loop: u1, u2 given\n"
      "  rigmpc run --plant udp:127.0.0.1:15701,127.0.0.1:15710 --clock lockstep  # with rigmpc emulate\n"
      "  rigmpc run --scenario long/operator --console --log out/run.csv   # then open http://127.0.0.1:8080/\n"
      "  rigmpc run --plant can:can0 --learnt rig.learnt.yaml   # every run from what the last one learnt");
  const CLI::Option* controller = sub.get_option("--controller");
  return [opt, controller, console] {
    opt->controller_given = controller->count() > 0;
    opt->console = console->count() > 0;
    return Run(*opt);
  };
}

const Registration kRegistration{"run", "Run a controller on a scenario (the MPC on the emulator by default)", &SetUp};

}  // namespace
}  // namespace rigmpc::app
