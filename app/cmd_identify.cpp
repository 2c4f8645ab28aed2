// rigmpc identify: the report's identification experiments (section 1) on a plant, or the same fit
// from a logged run; a table next to the report's models, JSON, PNG figures and the YAML block for
// config/rig.yaml.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "command.hpp"
#include "identify_plots.hpp"
#include "json_out.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/emulator_config.hpp"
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
  int motor = 0;
  std::string direction;
  std::string write;
  std::string json;
  std::string plot;
  std::string config = "config/rig.yaml";
  std::string emulator_config = "config/emulator.yaml";
};

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

const FirstOrderModel* ReferenceModel(const PlantConfig& plant, const std::string& name) {
  for (const MotorConfig& m : plant.motors)
    for (const FirstOrderModel* f : {&m.positive, &m.negative})
      if (f->name == name) return f;
  return nullptr;
}

void PrintTable(std::ostream& out, const std::vector<IdentifiedStep>& steps, const PlantConfig& reference,
                const std::string& reference_name) {
  char line[256];
  std::snprintf(line, sizeof line, "%-5s  %8s  %7s  %6s  %7s  %8s  %9s  %7s  |  %-6s %6s  %7s  %8s  |  %7s  %7s  %8s\n",
                "model", "op u [V]", "step", "A0", "tau [s]", "op y [V]", "dead zone", "R^2", reference_name.c_str(),
                "A0", "tau [s]", "op y [V]", "dA0", "dtau", "d op y");
  out << line;
  for (const IdentifiedStep& s : steps) {
    const FirstOrderModel& m = s.model;
    std::snprintf(line, sizeof line, "%-5s  %+8.3f  %+7.3f  %6.2f  %7.3f  %+8.3f  %9.3f  %7.5f  |", m.name.c_str(),
                  m.op_command, s.du, m.A0, m.tau, m.op_speed, s.implied_dead_zone(), s.fit.r2);
    out << line;
    if (const FirstOrderModel* r = ReferenceModel(reference, m.name)) {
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

std::string CharacteristicYaml(const std::vector<CharacteristicPoint>& points) {
  std::string s = "[";
  for (const CharacteristicPoint& p : points)
    s += (s.size() > 1 ? ", [" : "[") + Fmt("%.3f", p.command) + ", " + Fmt("%.3f", p.speed) + "]";
  return s + "]";
}

// The plant section with the identified models in place of the configured ones (others kept), and
// the static characteristics of `base` (identified ones where `identified_characteristic[motor]`).
std::string PlantYaml(const std::vector<IdentifiedStep>& steps, const PlantConfig& base, const std::string& how,
                      const std::array<bool, 2>& identified_characteristic = {false, false}) {
  std::ostringstream y;
  y << "# plant section identified by `" << how << "`\n"
    << "# (models and characteristics not identified here are copied from the configuration, marked 'configured')\n"
    << "plant:\n  ts: " << base.ts << "\n  speed_limit: " << base.speed_limit << "\n  motors:\n";
  for (int i = 0; i < 2; ++i) {
    const MotorConfig& m = base.motors[static_cast<std::size_t>(i)];
    const IdentifiedStep* found[2] = {nullptr, nullptr};
    for (const IdentifiedStep& s : steps)
      if (s.motor == i + 1) found[s.model.op_speed > 0 ? 0 : 1] = &s;  // the last one of each wins
    double dz = 0;
    int n = 0;
    for (const IdentifiedStep* s : found)
      if (s) {
        dz += s->implied_dead_zone();
        ++n;
      }
    y << "    - command_limits: [" << m.command_min << ", " << m.command_max << "]\n"
      << "      dead_zone: " << Fmt("%.4f", n ? dz / n : m.dead_zone)
      << (n ? "     # mean of |op_command| - |op_speed| / A0\n" : "     # configured\n");
    for (int d = 0; d < 2; ++d) {
      const FirstOrderModel& f = found[d] ? found[d]->model : (d == 0 ? m.positive : m.negative);
      y << "      " << (d == 0 ? "positive" : "negative") << ": {A0: " << Fmt("%.3f", f.A0)
        << ", tau: " << Fmt("%.4f", f.tau) << ", op_command: " << Fmt("%.4f", f.op_command)
        << ", op_speed: " << Fmt("%.4f", f.op_speed) << "}   # " << f.name
        << (found[d] ? ", R^2 " + Fmt("%.5f", found[d]->fit.r2) : std::string(", configured")) << "\n";
    }
    const bool identified = identified_characteristic[static_cast<std::size_t>(i)];
    if (m.characteristic_positive.empty() && m.characteristic_negative.empty()) {
      if (identified) y << "      # static_characteristic: too few unsaturated moving points; the dead zone is used\n";
      continue;
    }
    y << "      static_characteristic:   # " << (identified ? "steady speed from motion [command V, speed V], unsaturated"
                                                           : "configured") << "\n";
    if (!m.characteristic_positive.empty())
      y << "        positive: " << CharacteristicYaml(m.characteristic_positive) << "\n";
    if (!m.characteristic_negative.empty())
      y << "        negative: " << CharacteristicYaml(m.characteristic_negative) << "\n";
  }
  return y.str();
}

int Run(const IdentifyOptions& opt, const std::string& command_line) {
  if (opt.log.empty() == opt.plant.empty())
    throw std::invalid_argument("identify: give exactly one of --log FILE.csv or --plant emulator");
  const int direction = opt.direction == "+" ? +1 : (opt.direction == "-" ? -1 : 0);
  const RigConfigFile rig = LoadRigConfig(opt.config);
  const double ts = rig.plant.ts;
  std::ostream& out = opt.json == "-" ? std::cerr : std::cout;  // stdout carries the JSON then
  nlohmann::json json;
  std::vector<IdentifiedStep> steps;
  std::vector<std::unique_ptr<IdentLog>> logs;

  if (!opt.plant.empty()) {
    if (opt.plant != "emulator")
      throw std::invalid_argument("identify: --plant must be 'emulator' (udp and can plants come with io/), got '" +
                                  opt.plant + "'");
    const EmulatorConfig ecfg = LoadEmulatorConfig(opt.emulator_config);
    if (opt.experiment == "static") {
      json["static"] = nlohmann::json::array();
      PlantConfig identified = rig.plant;
      std::array<bool, 2> swept{false, false};
      for (int motor = 1; motor <= 2; ++motor) {
        if (opt.motor != 0 && opt.motor != motor) continue;
        RigEmulator emu(ecfg, ts);
        EmulatorPlant plant(emu);
        StaticExperiment e;
        e.motor = motor;
        const StaticCharacteristic sc = RunStaticExperiment(plant, ts, e);
        out << "static characteristic of motor " << motor << " on the emulator (" << opt.emulator_config << "):\n"
            << "  from rest the shaft breaks away at +" << Fmt("%.2f", sc.breakaway_positive) << " / -"
            << Fmt("%.2f", sc.breakaway_negative) << " V; once moving it keeps moving down to +"
            << Fmt("%.2f", sc.hold_positive) << " / -" << Fmt("%.2f", sc.hold_negative) << " V\n"
            << "  the speed saturates at " << Fmt("%+.2f", sc.max_speed) << " / " << Fmt("%+.2f", sc.min_speed)
            << " V\n  command   from rest   from motion\n";
        nlohmann::json points = nlohmann::json::array();
        for (const StaticPoint& p : sc.points) {
          if (std::abs(std::remainder(p.command, 0.25)) < 1e-9 ||
              (std::abs(p.command) >= 0.95 && std::abs(p.command) <= 1.6))
            out << "  " << Fmt("%+6.2f", p.command) << "    " << Fmt("%+7.3f", p.speed_from_rest) << "     "
                << Fmt("%+7.3f", p.speed_from_motion) << "\n";
          points.push_back({{"command", p.command}, {"from_rest", p.speed_from_rest},
                            {"from_motion", p.speed_from_motion}});
        }
        json["static"].push_back({{"motor", motor}, {"breakaway_positive", sc.breakaway_positive},
                                  {"breakaway_negative", sc.breakaway_negative}, {"hold_positive", sc.hold_positive},
                                  {"hold_negative", sc.hold_negative}, {"max_speed", sc.max_speed},
                                  {"min_speed", sc.min_speed}, {"points", points}});
        if (!opt.plot.empty()) out << "  plot: " << PlotStaticCharacteristic(opt.plot, sc) << "\n";
        MotorConfig& m = identified.motors[static_cast<std::size_t>(motor - 1)];
        m.characteristic_positive = SelectCharacteristic(sc, +1);
        m.characteristic_negative = SelectCharacteristic(sc, -1);
        swept[static_cast<std::size_t>(motor - 1)] = true;
        out << "  static_characteristic (the friction model's input map): positive "
            << CharacteristicYaml(m.characteristic_positive) << ", negative "
            << CharacteristicYaml(m.characteristic_negative) << "\n";
      }
      if (!opt.write.empty()) {
        std::ofstream f(opt.write);
        if (!f) throw std::runtime_error(opt.write + ": cannot open for writing");
        f << PlantYaml({}, identified, command_line, swept);
        out << "wrote " << opt.write << "\n";
      }
      WriteJson(json, opt.json);
      return kExitOk;
    }
    if (opt.experiment != "step")
      throw std::invalid_argument("identify: --experiment must be static or step, got '" + opt.experiment + "'");
    for (const StepExperiment& e : ReportStepExperiments()) {
      if ((opt.motor != 0 && e.motor != opt.motor) || (direction != 0 && e.direction != direction)) continue;
      RigEmulator emu(ecfg, ts);
      EmulatorPlant plant(emu);
      auto log = std::make_unique<IdentLog>();
      steps.push_back(IdentifyStep(plant, ts, e, log.get()));
      logs.push_back(std::move(log));
    }
    out << "step experiments on the emulator (" << opt.emulator_config << "), Ts = " << ts * 1e3
        << " ms: saturate, lower to the operating point, step (report, sections 1.3 and 1.5)\n";
    PrintTable(out, steps, ReportPlantConfig(), "report");
    if ((opt.motor == 0 || opt.motor == 1) && direction >= 0) {
      RigEmulator emu(ecfg, ts);
      EmulatorPlant plant(emu);
      const IdentifiedStep v = IdentifyStep(plant, ts, ReportValidationExperiment());
      out << "validation (section 1.4: from 1.2 V, a -0.05 V step): A0 = " << Fmt("%.2f", v.model.A0)
          << ", tau = " << Fmt("%.3f", v.model.tau) << " s at " << Fmt("%.2f", v.model.op_speed)
          << " V; the report found A0 = 30 with the same pole\n";
      json["validation"] = StepJson(v);
    }
  } else {
    const IdentLog log = LoadIdentLog(opt.log);
    StepSearchOptions search;
    search.motor = opt.motor;
    search.direction = direction;
    steps = IdentifySteps(log, search);
    if (steps.empty())
      throw ConfigError(opt.log + ": no step experiment found (a held nonzero command of one motor for at least " +
                        Fmt("%.0f", search.min_hold) + " s at a moving speed, then a step of at most " +
                        Fmt("%.2f", search.max_step) + " V held as long)");
    for (std::size_t i = 0; i < steps.size(); ++i) logs.push_back(std::make_unique<IdentLog>(log));
    out << "step experiments found in " << opt.log << ":\n";
    PrintTable(out, steps, rig.plant, "config");
  }

  json["models"] = nlohmann::json::array();
  for (const IdentifiedStep& s : steps) json["models"].push_back(StepJson(s));
  if (!opt.plot.empty()) {
    std::vector<const IdentLog*> raw;
    for (std::size_t i = 0; i < steps.size(); ++i) {
      raw.push_back(logs[i].get());
      out << "plot: " << PlotStepFit(opt.plot, *logs[i], steps[i]) << "\n";
      if (!opt.plant.empty()) {
        const std::string csv = opt.plot + "/step_" + StepFileStem(steps[i].model.name) + ".csv";
        WriteIdentLog(*logs[i], csv);
        out << "log:  " << csv << "\n";
      }
    }
    if (steps.size() > 1) out << "plot: " << PlotStepFits(opt.plot, raw, steps) << "\n";
  }
  if (!opt.write.empty()) {
    std::ofstream f(opt.write);
    if (!f) throw std::runtime_error(opt.write + ": cannot open for writing");
    f << PlantYaml(steps, rig.plant, command_line);
    out << "wrote " << opt.write << "\n";
  }
  WriteJson(json, opt.json);
  return kExitOk;
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<IdentifyOptions>();
  sub.add_option("--log", opt->log, "identify from a CSV log with columns t,u1,u2,y (a run log will do)");
  sub.add_option("--plant", opt->plant, "run the experiments on a plant: emulator (in-process)");
  sub.add_option("--experiment", opt->experiment, "with --plant: static (figure 1.1) or step (sections 1.3, 1.5)")
      ->check(CLI::IsMember({"static", "step"}))
      ->capture_default_str();
  sub.add_option("--motor", opt->motor, "only motor 1 or 2 (default: both)")->check(CLI::IsMember({1, 2}));
  sub.add_option("--direction", opt->direction, "only + or - (the sign of the speed; default: both)")
      ->check(CLI::IsMember({"+", "-"}));
  sub.add_option("--write", opt->write,
                 "write the identified plant section (YAML for config/rig.yaml) to FILE: the models (step) or the "
                 "static characteristics (static)");
  sub.add_option("--json", opt->json, "write {\"models\": [...]} to FILE, or '-' for stdout");
  sub.add_option("--plot", opt->plot, "write PNG figures (and, for --plant, the experiment logs as CSV) to DIR");
  sub.add_option("--config", opt->config, "rig configuration (Ts, the models to compare with)")->capture_default_str();
  sub.add_option("--emulator-config", opt->emulator_config, "emulator parameters")->capture_default_str();
  sub.footer(
      "Examples:\n"
      "  rigmpc identify --plant emulator --experiment step --plot out/identify\n"
      "  rigmpc identify --plant emulator --experiment static --motor 1 --plot out/identify\n"
      "  rigmpc identify --log out/identify/step_G1p.csv --json -\n"
      "  rigmpc identify --plant emulator --experiment static --write out/plant_static.yaml\n"
      "The step experiment: saturate, lower the command to the operating point, step by a small amount;\n"
      "A0, tau and the operating speed are fitted by least squares over the whole response.");
  return [opt] {
    std::string how = "rigmpc identify";
    if (!opt->log.empty()) how += " --log " + opt->log;
    if (!opt->plant.empty()) how += " --plant " + opt->plant + " --experiment " + opt->experiment;
    if (opt->motor) how += " --motor " + std::to_string(opt->motor);
    if (!opt->direction.empty()) how += " --direction " + opt->direction;
    return Run(*opt, how);
  };
}

const Registration kRegistration{"identify", "Identify the first-order models (report, section 1)", &SetUp};

}  // namespace
}  // namespace rigmpc::app
