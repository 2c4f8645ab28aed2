// rigmpc identify: the report's identification experiments (section 1) on any plant, or the same fit
// from a logged run; a table next to the configured models, JSON, PNG figures, each experiment's log,
// and the rig config with the identified plant section.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "command.hpp"
#include "config_search.hpp"
#include "experiment_runner.hpp"
#include "identify_plots.hpp"
#include "json_out.hpp"
#include "plant_factory.hpp"
#include "plant_yaml.hpp"
#include "rigmpc/model/identify.hpp"
#include "rigmpc/model/identify_characteristic.hpp"
#include "rigmpc/model/identify_experiment.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::app {
namespace {

struct IdentifyOptions {
  std::string log;
  std::string plant;
  std::string experiment = "step";
  std::string scenario;
  std::string clock;               // default: fast on the emulator, realtime on a device
  int motor = 0;
  std::string direction;
  std::string write;
  std::string json;
  std::string plot;
  std::string out = "out/identify";
  std::string config;              // found by config_search.hpp when empty
  std::string emulator_config;
};

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

const FirstOrderModel* ConfiguredModel(const PlantConfig& plant, const std::string& name) {
  for (const MotorConfig& m : plant.motors)
    for (const FirstOrderModel* f : {&m.positive, &m.negative})
      if (f->name == name) return f;
  return nullptr;
}

void PrintTable(std::ostream& out, const std::vector<IdentifiedStep>& steps, const PlantConfig& reference) {
  char line[256];
  std::snprintf(line, sizeof line, "%-5s  %8s  %7s  %6s  %7s  %8s  %9s  %7s  |  %-6s %6s  %7s  %8s  |  %7s  %7s  %8s\n",
                "model", "op u [V]", "step", "A0", "tau [s]", "op y [V]", "dead zone", "R^2", "config", "A0",
                "tau [s]", "op y [V]", "dA0", "dtau", "d op y");
  out << line;
  for (const IdentifiedStep& s : steps) {
    const FirstOrderModel& m = s.model;
    std::snprintf(line, sizeof line, "%-5s  %+8.3f  %+7.3f  %6.2f  %7.3f  %+8.3f  %9.3f  %7.5f  |", m.name.c_str(),
                  m.op_command, s.du, m.A0, m.tau, m.op_speed, s.implied_dead_zone(), s.fit.r2);
    out << line;
    if (const FirstOrderModel* r = ConfiguredModel(reference, m.name)) {
      std::snprintf(line, sizeof line, "  %-6s %6.2f  %7.3f  %+8.3f  |  %+6.1f%%  %+6.1f%%  %+6.3f V", "", r->A0, r->tau,
                    r->op_speed, 100.0 * (m.A0 - r->A0) / r->A0, 100.0 * (m.tau - r->tau) / r->tau,
                    m.op_speed - r->op_speed);
      out << line;
    }
    out << "\n";
  }
}

nlohmann::json StepJson(const IdentifiedStep& s) {
  return {{"name", s.model.name},       {"A0", s.model.A0},          {"tau", s.model.tau},
          {"op_command", s.model.op_command}, {"op_speed", s.model.op_speed}, {"fit_r2", s.fit.r2},
          {"fit_rmse", s.fit.rmse},     {"step", s.du},              {"t_step", s.t_step},
          {"dead_zone", s.implied_dead_zone()}, {"motor", s.motor}};
}

nlohmann::json StaticJson(const StaticCharacteristic& sc) {
  nlohmann::json points = nlohmann::json::array();
  for (const StaticPoint& p : sc.points)
    points.push_back({{"command", p.command}, {"from_rest", p.speed_from_rest}, {"from_motion", p.speed_from_motion}});
  return {{"motor", sc.motor},         {"breakaway_positive", sc.breakaway_positive},
          {"breakaway_negative", sc.breakaway_negative}, {"hold_positive", sc.hold_positive},
          {"hold_negative", sc.hold_negative}, {"max_speed", sc.max_speed},
          {"min_speed", sc.min_speed}, {"points", points}};
}

void PrintStatic(std::ostream& out, const StaticCharacteristic& sc) {
  out << "  from rest the shaft breaks away at +" << Fmt("%.2f", sc.breakaway_positive) << " / -"
      << Fmt("%.2f", sc.breakaway_negative) << " V; once moving it keeps moving down to +"
      << Fmt("%.2f", sc.hold_positive) << " / -" << Fmt("%.2f", sc.hold_negative) << " V\n"
      << "  the speed saturates at " << Fmt("%+.2f", sc.max_speed) << " / " << Fmt("%+.2f", sc.min_speed)
      << " V\n  command   from rest   from motion\n";
  for (const StaticPoint& p : sc.points)
    if (std::abs(std::remainder(p.command, 0.25)) < 1e-9 || (std::abs(p.command) >= 0.95 && std::abs(p.command) <= 1.6))
      out << "  " << Fmt("%+6.2f", p.command) << "    " << Fmt("%+7.3f", p.speed_from_rest) << "     "
          << Fmt("%+7.3f", p.speed_from_motion) << "\n";
}

// The static sweep of each selected motor.
void RunStatic(const IdentifyOptions& opt, ExperimentRunner& runner, const PlantConfig& base, Identified& found,
               nlohmann::json& json, std::ostream& out) {
  json["static"] = nlohmann::json::array();
  found.characteristics = base;
  for (int motor = 1; motor <= 2; ++motor) {
    if (opt.motor != 0 && opt.motor != motor) continue;
    StaticExperiment e;
    e.motor = motor;
    const StaticCharacteristic sc = ReadStaticCharacteristic(runner.Run(StaticExperimentScenario(e)), e);
    out << "static characteristic of motor " << motor << " on " << runner.plant_name() << " (log " << runner.last_csv()
        << "):\n";
    PrintStatic(out, sc);
    json["static"].push_back(StaticJson(sc));
    if (!opt.plot.empty()) out << "  plot: " << PlotStaticCharacteristic(opt.plot, sc) << "\n";
    const std::size_t i = static_cast<std::size_t>(motor - 1);
    MotorConfig& m = found.characteristics.motors[i];
    m.characteristic_positive = SelectCharacteristic(sc, +1);
    m.characteristic_negative = SelectCharacteristic(sc, -1);
    found.characteristic[i] = true;
    out << "  static_characteristic (the friction model's input map): positive "
        << CharacteristicYaml(m.characteristic_positive) << ", negative "
        << CharacteristicYaml(m.characteristic_negative) << "\n";
  }
}

// The steps found in a log that are models of the shaft (CheckIdentifiedStep); the others are
// named on `out` with the reason.
std::vector<IdentifiedStep> UsableSteps(const std::vector<IdentifiedStep>& steps, const IdentLog& log, double ts,
                                        double speed_limit, std::ostream& out) {
  std::vector<IdentifiedStep> usable;
  for (const IdentifiedStep& s : steps) {
    const double held = log.t[s.last - 1] - s.t_step;
    try {
      CheckIdentifiedStep(s, held, ts, speed_limit,
                          s.model.name + " step at " + Fmt("%.2f", s.t_step) + " s from " + Fmt("%.2f", s.model.op_command) + " V");
      usable.push_back(s);
    } catch (const StepExperimentError& e) {
      out << "  skipped: " << e.what() << "\n";
    }
  }
  return usable;
}

// The report's step experiments (and the validation of section 1.4 with motor 1 +).
void RunSteps(const IdentifyOptions& opt, ExperimentRunner& runner, double ts, double speed_limit, Identified& found,
              std::vector<IdentLog>& logs, nlohmann::json& json, std::ostream& out) {
  const int direction = opt.direction == "+" ? +1 : (opt.direction == "-" ? -1 : 0);
  for (const StepExperiment& e : ReportStepExperiments()) {
    if ((opt.motor != 0 && e.motor != opt.motor) || (direction != 0 && e.direction != direction)) continue;
    logs.push_back(runner.Run(StepExperimentScenario(e)));
    found.steps.push_back(FitStepExperiment(logs.back(), e, ts, speed_limit));
    out << "  " << e.name() << ": log " << runner.last_csv() << "\n";
  }
  if ((opt.motor == 0 || opt.motor == 1) && direction >= 0) {
    const StepExperiment e = ReportValidationExperiment();
    Scenario sc = StepExperimentScenario(e);
    sc.name = "validation_G1p";
    try {
      const IdentifiedStep v = FitStepExperiment(runner.Run(sc), e, ts, speed_limit);
      out << "validation (section 1.4: from 1.2 V, a -0.05 V step): A0 = " << Fmt("%.2f", v.model.A0)
          << ", tau = " << Fmt("%.3f", v.model.tau) << " s at " << Fmt("%.2f", v.model.op_speed)
          << " V; the report found A0 = 30 with G1+'s pole\n";
      json["validation"] = StepJson(v);
    } catch (const std::runtime_error& err) {
      if (std::string(err.what()).find("safe stop") != std::string::npos) throw;
      out << "validation (section 1.4): no fit (" << err.what() << ")\n";
    }
  }
}

void WriteConfig(const IdentifyOptions& opt, const Identified& found, const PlantConfig& base, const std::string& how,
                 std::ostream& out) {
  std::ifstream in(opt.config);
  std::stringstream text;
  text << in.rdbuf();
  const std::string written = ReplacePlantSection(text.str(), PlantYaml(found, base, how));
  const std::filesystem::path parent = std::filesystem::path(opt.write).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  std::ofstream f(opt.write);
  if (!f || !(f << written)) throw std::runtime_error(opt.write + ": cannot write");
  f.close();
  (void)LoadRigConfig(opt.write);  // what was written loads
  out << "wrote " << opt.write << ": " << opt.config << " with the identified plant section (rigmpc run --config "
      << opt.write << ")\n";
}

int Run(IdentifyOptions opt, const std::string& how) {
  if (opt.log.empty() == opt.plant.empty())
    throw std::invalid_argument("identify: give exactly one of --log FILE.csv or --plant emulator|udp:...|can:IFACE");
  ResolveConfig(opt.config, &opt.emulator_config);
  const RigConfigFile rig = LoadRigConfig(opt.config);
  const double ts = rig.plant.ts;
  std::ostream& out = opt.json == "-" ? std::cerr : std::cout;  // stdout carries the JSON then
  nlohmann::json json;
  Identified found;
  std::vector<IdentLog> logs;

  if (!opt.plant.empty()) {
    const std::string default_clock = opt.plant == "emulator" ? "fast" : "realtime";
    const ClockMode clock = ParseClockMode(opt.clock.empty() ? default_clock : opt.clock);
    const SimulationSetup setup = LoadSimulationSetup(rig, opt.emulator_config);
    ExperimentRunner runner(rig, setup, opt.plant, clock, opt.out);
    if (!opt.scenario.empty()) {
      const Scenario sc = LoadScenario(opt.scenario);
      if (!sc.open_loop)
        throw std::invalid_argument("identify: --scenario " + opt.scenario + " has no open_loop commands");
      logs.push_back(runner.Run(sc));
      StepSearchOptions search;
      search.motor = opt.motor;
      search.direction = opt.direction == "+" ? +1 : (opt.direction == "-" ? -1 : 0);
      found.steps = UsableSteps(IdentifySteps(logs.back(), search), logs.back(), ts, rig.plant.speed_limit, out);
      logs.resize(found.steps.size(), logs.back());
      out << sc.name << " on " << runner.plant_name() << " (log " << runner.last_csv() << "): " << found.steps.size()
          << " step(s) found\n";
    } else if (opt.experiment == "static") {
      RunStatic(opt, runner, rig.plant, found, json, out);
    } else {
      out << "step experiments on " << runner.plant_name() << ", Ts = " << ts * 1e3
          << " ms: saturate, lower to the operating point, step (report, sections 1.3 and 1.5)\n";
      RunSteps(opt, runner, ts, rig.plant.speed_limit, found, logs, json, out);
    }
  } else {
    const IdentLog log = LoadIdentLog(opt.log);
    StepSearchOptions search;
    search.motor = opt.motor;
    search.direction = opt.direction == "+" ? +1 : (opt.direction == "-" ? -1 : 0);
    const std::vector<IdentifiedStep> steps = IdentifySteps(log, search);
    if (steps.empty())
      throw ConfigError(opt.log + ": no step experiment found (a held nonzero command of one motor for at least " +
                        Fmt("%.0f", search.min_hold) + " s at a moving speed, then a step of at most " +
                        Fmt("%.2f", search.max_step) + " V held as long)");
    found.steps = UsableSteps(steps, log, ts, rig.plant.speed_limit, out);
    if (found.steps.empty())
      throw ConfigError(opt.log + ": no step in it is a model of the shaft (each one's reason above)");
    logs.assign(found.steps.size(), log);
    out << "step experiments found in " << opt.log << ":\n";
  }
  if (!found.steps.empty()) PrintTable(out, found.steps, rig.plant);

  json["models"] = nlohmann::json::array();
  for (const IdentifiedStep& s : found.steps) json["models"].push_back(StepJson(s));
  if (!opt.plot.empty() && !found.steps.empty()) {
    std::vector<const IdentLog*> raw;
    for (std::size_t i = 0; i < found.steps.size(); ++i) {
      raw.push_back(&logs[i]);
      out << "plot: " << PlotStepFit(opt.plot, logs[i], found.steps[i]) << "\n";
    }
    if (found.steps.size() > 1) out << "plot: " << PlotStepFits(opt.plot, raw, found.steps) << "\n";
  }
  if (!opt.write.empty()) WriteConfig(opt, found, rig.plant, how, out);
  WriteJson(json, opt.json);
  return kExitOk;
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<IdentifyOptions>();
  sub.add_option("--log", opt->log, "identify from a CSV log with columns t,u1,u2,y (a run log will do)");
  sub.add_option("--plant", opt->plant, std::string("run the experiments on a plant: ") + kPlantHelp);
  sub.add_option("--experiment", opt->experiment, "with --plant: static (figure 1.1) or step (sections 1.3, 1.5)")
      ->check(CLI::IsMember({"static", "step"}))
      ->capture_default_str();
  sub.add_option("--scenario", opt->scenario,
                 "with --plant: run this open-loop scenario (open_loop: u1, u2) instead and fit the steps it holds");
  sub.add_option("--clock", opt->clock,
                 "fast (the default on the emulator), realtime (the default on a device) or lockstep (with "
                 "`rigmpc emulate --clock lockstep`)")
      ->check(CLI::IsMember({"fast", "realtime", "lockstep"}));
  sub.add_option("--motor", opt->motor, "only motor 1 or 2 (default: both)")->check(CLI::IsMember({1, 2}));
  sub.add_option("--direction", opt->direction, "only + or - (the sign of the speed; default: both)")
      ->check(CLI::IsMember({"+", "-"}));
  sub.add_option("--write", opt->write,
                 "write the rig config (--config) with the identified plant section to FILE: the models, operating "
                 "points and dead zones (step), the static characteristics (static)");
  sub.add_option("--json", opt->json, "write {\"models\": [...]} to FILE, or '-' for stdout");
  sub.add_option("--plot", opt->plot, "write PNG figures to DIR");
  sub.add_option("--out", opt->out, "with --plant: each experiment's log, DIR/NAME.csv (t,u1,u2,y)")
      ->capture_default_str();
  sub.add_option("--config", opt->config, kConfigHelp);
  sub.add_option("--emulator-config", opt->emulator_config,
                 "emulator parameters for --plant emulator (default: emulator.yaml next to the rig config)");
  sub.footer(
      "Examples:\n"
      "  rigmpc identify --plant emulator --experiment step --plot out/identify\n"
      "  rigmpc identify --plant can:can0 --experiment step --write out/rig.yaml          # a rig\n"
      "  rigmpc identify --plant can:can0 --experiment static --config out/rig.yaml --write out/rig.yaml\n"
      "  rigmpc identify --plant udp --clock lockstep --experiment step   # with `rigmpc emulate --clock lockstep`\n"
      "  rigmpc identify --log out/identify/step_G1p.csv --json -\n"
      "The experiments run open loop through the tick loop with the supervisor armed (overspeed, lost samples,\n"
      "device faults and Ctrl-C end in the safe stop, exit 1). The step experiment: saturate, lower the\n"
      "command to the operating point, step by a small amount; A0, tau and the operating speed are fitted by\n"
      "least squares over the whole response (5 x 29 s). The static sweep: 101 commands per motor, each\n"
      "from rest and from motion (about an hour per motor on a rig).");
  return [opt] {
    std::string how = "rigmpc identify";
    if (!opt->log.empty()) how += " --log " + opt->log;
    if (!opt->plant.empty())
      how += " --plant " + opt->plant +
             (opt->scenario.empty() ? " --experiment " + opt->experiment : " --scenario " + opt->scenario);
    if (opt->motor) how += " --motor " + std::to_string(opt->motor);
    if (!opt->direction.empty()) how += " --direction " + opt->direction;
    return Run(*opt, how);
  };
}

const Registration kRegistration{"identify", "Identify the first-order models (report, section 1) on any plant",
                                 &SetUp};

}  // namespace
}  // namespace rigmpc::app
