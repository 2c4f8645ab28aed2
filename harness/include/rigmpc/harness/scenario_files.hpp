#pragma once
// The scenario files next to a rig config (CONFIG_DIR/scenarios/*.yaml, sorted), the default of the
// subcommands that run many scenarios and of the benchmarks' closed-loop sequences.
#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace rigmpc {

/// `command` names the caller in the error when there are none; `requirement_only` leaves out
/// demo.yaml (the main job's tour, not a requirement scenario).
inline std::vector<std::string> ScenarioFiles(const std::string& config, const std::string& command,
                                              bool requirement_only) {
  const std::filesystem::path dir = std::filesystem::path(config).parent_path() / "scenarios";
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".yaml" &&
        !(requirement_only && e.path().filename() == "demo.yaml"))
      files.push_back(e.path().string());
  if (files.empty()) throw std::invalid_argument(command + ": no scenarios in " + dir.string() + " (give --scenarios)");
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace rigmpc
