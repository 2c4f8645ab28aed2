// rigmpc design: the model matrices and every controller's gains, as JSON (docs/design.md).
#include <iostream>

#include "command.hpp"
#include "config_search.hpp"
#include "design_json.hpp"
#include "json_out.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::app {
namespace {

struct DesignOptions {
  std::string config;           // found by config_search.hpp when empty
  std::string controller = "all";
  std::string json = "-";
};

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<DesignOptions>();
  sub.add_option("--config", opt->config, kConfigHelp);
  sub.add_option("--controller", opt->controller,
                 "which part to print: model, pi, lqr, lqi, mpc, kalman or all (the default)")
      ->capture_default_str();
  sub.add_option("--json", opt->json, "write the JSON to FILE, or '-' for stdout")->capture_default_str();
  sub.footer("Example: rigmpc design --controller lqi --json -\n"
             "The model part: a, B (eq. 3.9), Ad, Bd (exact ZOH at Ts) per region; u = -K x for gains.");
  return [opt] {
    ResolveConfig(opt->config);
    const RigConfigFile cfg = LoadRigConfig(opt->config);
    nlohmann::json out = DesignJson(cfg, opt->controller);
    WriteJson(out, opt->json);
    return kExitOk;
  };
}

const Registration kRegistration{"design", "Print the model matrices and controller gains (JSON)", &SetUp};

}  // namespace
}  // namespace rigmpc::app
