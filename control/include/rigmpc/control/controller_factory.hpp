#pragma once
// Controllers by name, so that --controller / --controllers swap them. Each name maps to one maker
// in a table (control/src/controller_factory.cpp); a new controller is one line there:
//   {"mpc", "condensed linear MPC (mpc/)", &MakeMpc},

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {

using ControllerMaker = std::unique_ptr<Controller> (*)(const std::string& name, const RigConfigFile& cfg);

struct ControllerEntry {
  const char* name;
  const char* description;
  ControllerMaker make;
};

/// Every known controller, in the order `compare` runs them by default.
std::span<const ControllerEntry> ControllerTable();
std::vector<std::string> ControllerNames();

/// Builds a controller from the config sections it reads (pi, lqr, lqi, ...). Throws
/// std::invalid_argument for an unknown name (the message lists the known ones) and ConfigError
/// for a bad section.
std::unique_ptr<Controller> MakeController(const std::string& name, const RigConfigFile& cfg);

/// The command limits every controller runs under, from the plant config.
ControlLimits CommandLimits(const PlantConfig& plant);

}  // namespace rigmpc
