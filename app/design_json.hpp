#pragma once
// The `rigmpc design` JSON, one part per subsystem ("model", "pi", "lqr", "lqi", "mpc", "kalman").
// Each part registers itself from its own file:
//   static const rigmpc::app::DesignPart kPart{"kalman", &KalmanJson};
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::app {

using DesignPartFn = nlohmann::json (*)(const RigConfigFile& cfg);

struct DesignPart {
  DesignPart(std::string name, DesignPartFn fn);
};

/// `which` is "all" or one part name; an unknown part throws std::invalid_argument.
nlohmann::json DesignJson(const RigConfigFile& cfg, const std::string& which);
std::vector<std::string> DesignPartNames();

}  // namespace rigmpc::app
