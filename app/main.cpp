// rigmpc: model-predictive control of the DC motor and brake rig.
#include <algorithm>
#include <iostream>
#include <map>

#include "command.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc::app {
std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace rigmpc::app

int main(int argc, char** argv) {
  using namespace rigmpc::app;
  CLI::App app{
      "rigmpc: model-predictive control of the DC motor and brake rig.\n"
      "Two current-controlled motors and a brake on one shaft; speeds and commands in volts.\n"
      "Each 5 ms tick: Kalman estimate of speed and brake disturbance, a condensed MPC QP, commands\n"
      "to the rig (SocketCAN), a hardware-in-the-loop peer (UDP) or the built-in emulator.\n\n"
      "Example: rigmpc run --clock fast --scenario steps_large --plot out/run.png\n"
      "The configuration: --config FILE, else $RIGMPC_CONFIG, else ./config/rig.yaml, else the installed\n"
      "share/rigmpc/rig.yaml; every command says which file it read."};
  app.set_version_flag("--version", std::string("rigmpc ") + RIGMPC_VERSION);
  app.require_subcommand(1);
  app.fallthrough();
  auto& commands = Commands();
  std::sort(commands.begin(), commands.end(), [](const Command& a, const Command& b) { return a.name < b.name; });
  std::map<CLI::App*, Runner> runners;
  for (const Command& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runners[sub] = c.set_up(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadUsage;
  }
  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) return run();
  } catch (const rigmpc::ConfigError& e) {
    std::cerr << "rigmpc: " << e.what() << "\n";
    return kExitBadUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "rigmpc: " << e.what() << "\n";
    return kExitBadUsage;
  } catch (const std::exception& e) {
    std::cerr << "rigmpc: runtime fault: " << e.what() << "\n";
    return kExitRuntimeFault;
  }
  return kExitBadUsage;
}
