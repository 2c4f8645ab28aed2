#pragma once
// The `rigmpc design` JSON, one part per subsystem. Each subsystem adds its part in design_json.cpp.
#include <nlohmann/json.hpp>

#include <string>

#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::app {

/// `which` is "all" or one part name; an unknown part throws std::invalid_argument.
nlohmann::json DesignJson(const RigConfigFile& cfg, const std::string& which);

}  // namespace rigmpc::app
