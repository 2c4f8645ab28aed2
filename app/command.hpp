#pragma once
// Each subcommand registers itself from its own file:
//   static const rigmpc::app::Registration kReg{"design", "...", &SetUp};
// SetUp adds the options to the subcommand and returns the function that runs it.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace rigmpc::app {

/// Exit codes (docs/design.md, "Command line").
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntimeFault = 1;
inline constexpr int kExitBadUsage = 2;

using Runner = std::function<int()>;
using SetUpFn = Runner (*)(CLI::App& sub);

struct Command {
  std::string name;
  std::string description;
  SetUpFn set_up;
};

std::vector<Command>& Commands();

struct Registration {
  Registration(std::string name, std::string description, SetUpFn set_up) {
    Commands().push_back({std::move(name), std::move(description), set_up});
  }
};

}  // namespace rigmpc::app
