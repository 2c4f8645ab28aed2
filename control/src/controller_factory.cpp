#include "rigmpc/control/controller_factory.hpp"

#include <array>
#include <stdexcept>

#include "rigmpc/control/lqi.hpp"
#include "rigmpc/control/lqr.hpp"
#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/control/pi.hpp"

namespace rigmpc {
namespace {

std::unique_ptr<Controller> MakePi(const std::string& name, const RigConfigFile& cfg) {
  const PiConfig c = ParsePiConfig(cfg.root["pi"]);
  return std::make_unique<PiController>(name, DesignPi(cfg.plant, c), CommandLimits(cfg.plant));
}

std::unique_ptr<Controller> MakePiReport(const std::string& name, const RigConfigFile& cfg) {
  const PiConfig c = ParsePiConfig(cfg.root["pi"]);
  return std::make_unique<PiController>(name, DesignPi(cfg.plant, c, c.report_kp), CommandLimits(cfg.plant));
}

std::unique_ptr<Controller> MakeLqr(const std::string& name, const RigConfigFile& cfg) {
  const LqrConfig c = ParseLqrConfig(cfg.root["lqr"]);
  return std::make_unique<LqrController>(name, DesignLqr(cfg.plant, c), CommandLimits(cfg.plant));
}

std::unique_ptr<Controller> MakeLqi(const std::string& name, const RigConfigFile& cfg) {
  const LqiConfig c = ParseLqiConfig(cfg.root["lqi"]);
  return std::make_unique<LqiController>(name, DesignLqi(cfg.plant, c), c, CommandLimits(cfg.plant));
}

std::unique_ptr<Controller> MakeMpc(const std::string& /*name*/, const RigConfigFile& cfg) {
  return std::make_unique<MpcController>(cfg.plant, ParseMpcConfig(cfg.root["mpc"]));
}

constexpr std::array kTable{
    ControllerEntry{"mpc", "condensed linear MPC with preview, offset-free, dense real-time QP", &MakeMpc},
    ControllerEntry{"pi", "the report's PI: Ti = tau, kp from a 6 dB discrete gain margin", &MakePi},
    ControllerEntry{"pi_report", "the same PI with the report's kp = 24", &MakePiReport},
    ControllerEntry{"lqr", "dlqr state feedback, Q = 1, R = diag(1, 5), reference feedforward", &MakeLqr},
    ControllerEntry{"lqi", "LQI, Tustin integrator times Ki = 500, R = diag(1, 20)", &MakeLqi},
};

}  // namespace

std::span<const ControllerEntry> ControllerTable() { return kTable; }

std::vector<std::string> ControllerNames() {
  std::vector<std::string> names;
  for (const ControllerEntry& e : kTable) names.emplace_back(e.name);
  return names;
}

std::unique_ptr<Controller> MakeController(const std::string& name, const RigConfigFile& cfg) {
  for (const ControllerEntry& e : kTable)
    if (name == e.name) return e.make(name, cfg);
  std::string known;
  for (const ControllerEntry& e : kTable) known += (known.empty() ? "" : ", ") + std::string(e.name);
  throw std::invalid_argument("unknown controller '" + name + "' (known: " + known + ")");
}

ControlLimits CommandLimits(const PlantConfig& plant) {
  ControlLimits l;
  for (std::size_t i = 0; i < 2; ++i) {
    l.u_min[i] = plant.motors[i].command_min;
    l.u_max[i] = plant.motors[i].command_max;
  }
  l.speed_limit = plant.speed_limit;
  return l;
}

}  // namespace rigmpc
