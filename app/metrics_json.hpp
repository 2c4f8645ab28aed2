#pragma once
// The run JSON's "metrics" object (docs/design.md): steps, brakes, sines, motor2_share_steady,
// u_tv_per_s, and more fields; NaN (a metric that does not exist) is written as null.
#include <nlohmann/json.hpp>

#include "rigmpc/control/metrics.hpp"

namespace rigmpc::app {

nlohmann::json MetricsJson(const RunMetrics& m);

}  // namespace rigmpc::app
