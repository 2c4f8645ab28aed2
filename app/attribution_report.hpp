#pragma once
// `rigmpc robustness`'s "where ... misses": the failure attribution (harness/robustness_attribution.hpp)
// for the terminal, and as report.json's "attribution".
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "rigmpc/harness/robustness_attribution.hpp"

namespace rigmpc::app {

/// The requirements `controller` misses somewhere, each with its first `knobs` knobs (by chi-square; none
/// whose groups pass alike), then the `steps` steps past the overshoot bound on the most plants.
void PrintAttribution(const FailureAttribution& a, const std::string& controller, std::size_t knobs, std::size_t steps,
                      std::ostream& os);

/// {"requirements": {"<requirement>": [{"knob", "spread", "chi_square", "groups": [{"label", "at", "plants",
/// "pass_rate"}]}]}, "overshoot_steps": [{"scenario", "t", "from", "to", "plants"}]}
nlohmann::json AttributionJson(const FailureAttribution& a);

}  // namespace rigmpc::app
