#include "config_search.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <stdexcept>

namespace rigmpc::app {
namespace {

namespace fs = std::filesystem;

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string Installed() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path share = exe.parent_path().parent_path() / "share" / "rigmpc";
    if (fs::is_directory(share, ec)) return share.string();
  }
#ifdef RIGMPC_INSTALL_DATADIR
  if (fs::is_directory(RIGMPC_INSTALL_DATADIR, ec)) return RIGMPC_INSTALL_DATADIR;
#endif
  return {};
}

// The source tree's config/ when this binary is the one its build tree made.
std::string SourceTree() {
#if defined(RIGMPC_BUILD_APP_DIR) && defined(RIGMPC_SOURCE_CONFIG_DIR)
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && fs::equivalent(exe.parent_path(), RIGMPC_BUILD_APP_DIR, ec) &&
      fs::is_directory(RIGMPC_SOURCE_CONFIG_DIR, ec))
    return RIGMPC_SOURCE_CONFIG_DIR;
#endif
  return {};
}

}  // namespace

std::string InstalledDataDir() { return Installed(); }

ConfigFiles FindConfig(const std::string& config_option) {
  ConfigFiles f;
  const std::string installed = Installed();
  const std::string source = SourceTree();
  if (!config_option.empty()) {
    f.rig = config_option;
    f.origin = "--config";
  } else if (const char* env = std::getenv(kConfigEnv); env != nullptr && *env != '\0') {
    std::error_code ec;
    f.rig = fs::is_directory(env, ec) ? (fs::path(env) / "rig.yaml").string() : std::string(env);
    f.origin = kConfigEnv;
  } else if (IsFile("config/rig.yaml")) {
    f.rig = "config/rig.yaml";
    f.origin = "./config";
  } else if (!installed.empty() && IsFile(fs::path(installed) / "rig.yaml")) {
    f.rig = (fs::path(installed) / "rig.yaml").string();
    f.origin = "installed";
  } else if (!source.empty() && IsFile(fs::path(source) / "rig.yaml")) {
    f.rig = (fs::path(source) / "rig.yaml").string();
    f.origin = "source tree";
  } else {
    throw std::invalid_argument(std::string("no rig configuration: give --config FILE or set ") + kConfigEnv +
                                "; there is no ./config/rig.yaml" +
                                (installed.empty() ? std::string(" and no installed share/rigmpc")
                                                   : " and no " + installed + "/rig.yaml"));
  }
  const std::string own = fs::path(f.rig).parent_path().string();
  f.dirs.push_back(own.empty() ? "." : own);
  if (fs::path(f.dirs.front()) != fs::path("config")) f.dirs.push_back("config");
  for (const std::string& d : {installed, source})
    if (!d.empty() && fs::path(f.dirs.front()) != fs::path(d)) f.dirs.push_back(d);
  return f;
}

std::string Companion(const ConfigFiles& files, const std::string& option, const std::string& name) {
  if (!option.empty()) return option;
  for (const std::string& d : files.dirs) {
    std::error_code ec;
    if (fs::exists(fs::path(d) / name, ec)) return (fs::path(d) / name).string();
  }
  return (fs::path(files.dirs.front()) / name).string();
}

std::string FindScenario(const ConfigFiles& files, const std::string& scenario) {
  if (IsFile(scenario)) return scenario;
  for (const std::string& d : files.dirs)
    for (const std::string& name : {scenario, scenario + ".yaml"})
      if (IsFile(fs::path(d) / "scenarios" / name)) return (fs::path(d) / "scenarios" / name).string();
  return scenario;  // the loader names the missing file
}

std::string ScenarioAnchor(const ConfigFiles& files) {
  return (fs::path(Companion(files, "", "scenarios")).parent_path() / "rig.yaml").string();
}

ConfigFiles ResolveConfig(std::string& config, std::string* emulator_config, bool quiet) {
  ConfigFiles files = FindConfig(config);
  config = files.rig;
  if (emulator_config) *emulator_config = Companion(files, *emulator_config, "emulator.yaml");
  if (!quiet) std::cerr << "rigmpc: config " << files.rig << " (" << files.origin << ")\n";
  return files;
}

}  // namespace rigmpc::app
