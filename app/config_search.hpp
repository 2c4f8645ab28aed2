#pragma once
// Where the configuration comes from, whatever the working directory. The rig config is
//   --config FILE, else $RIGMPC_CONFIG (a file, or a directory holding rig.yaml), else
//   ./config/rig.yaml, else the installed PREFIX/share/rigmpc/rig.yaml (PREFIX: the parent of the
//   binary's directory, then the prefix the build was configured with), else, for the binary in
//   its build tree (build/app/rigmpc), the source tree's config/.
// Its companions (emulator.yaml, scenarios/) are looked up next to it first, then in ./config and
// the installed directory, so that a rig config written anywhere (`identify --write`) still finds
// the shipped emulator and scenarios. Every command says on stderr which rig config it read.

#include <string>
#include <vector>

namespace rigmpc::app {

inline constexpr const char* kConfigEnv = "RIGMPC_CONFIG";
inline constexpr const char* kConfigHelp =
    "rig configuration (default: $RIGMPC_CONFIG, else ./config/rig.yaml, else the installed share/rigmpc/rig.yaml)";

struct ConfigFiles {
  std::string rig;                 // the rig config to load
  std::string origin;              // how it was found: --config, RIGMPC_CONFIG, ./config, installed or source tree
  std::vector<std::string> dirs;   // where companions are looked up, in order
};

/// Throws std::invalid_argument naming the places tried when there is no rig config.
ConfigFiles FindConfig(const std::string& config_option);
/// `option` when given; else the first of files.dirs that holds `name`, DIR/name (the first
/// directory's when none does, so that the error names it).
std::string Companion(const ConfigFiles& files, const std::string& option, const std::string& name);
/// A scenario given as a path, or by name: scenarios/NAME or scenarios/NAME.yaml in files.dirs.
std::string FindScenario(const ConfigFiles& files, const std::string& scenario);
/// A path in the directory that holds scenarios/ (for ScenarioFiles, which lists PARENT/scenarios).
std::string ScenarioAnchor(const ConfigFiles& files);
/// PREFIX/share/rigmpc of this binary when it exists, else the configured install prefix's; empty
/// when neither exists.
std::string InstalledDataDir();

/// The common case: resolves `config` and, when given, `emulator_config` in place (an empty option
/// takes the search's result) and says on stderr which rig config is read (unless quiet).
ConfigFiles ResolveConfig(std::string& config, std::string* emulator_config = nullptr, bool quiet = false);

}  // namespace rigmpc::app
