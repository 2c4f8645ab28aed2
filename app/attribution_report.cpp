#include "attribution_report.hpp"

#include <algorithm>
#include <cstdio>

#include "format_number.hpp"

namespace rigmpc::app {

void PrintAttribution(const FailureAttribution& a, const std::string& controller, std::size_t knobs, std::size_t steps,
                      std::ostream& os) {
  if (a.by_requirement.empty()) return;
  os << "\nwhere " << controller << " misses: each requirement's pass rate over the plants grouped by the " << knobs
     << " knobs most tied to it (chi-square)\n";
  char line[96];
  for (const std::string& req : RequirementNames()) {
    const auto it = a.by_requirement.find(req);
    if (it == a.by_requirement.end()) continue;
    os << "  " << req << "\n";
    // A knob whose groups pass alike tells nothing (a requirement every plant fails).
    for (std::size_t k = 0; k < std::min(knobs, it->second.size()) && it->second[k].chi_square > 0; ++k) {
      const KnobSplit& s = it->second[k];
      std::snprintf(line, sizeof line, "    %-22s", s.knob.c_str());
      std::string row = line;
      for (const KnobGroup& g : s.groups) {
        std::snprintf(line, sizeof line, "  %-9s %3.0f %% of %-4zu", (g.label + ":").c_str(), 100.0 * g.pass_rate,
                      g.plants);
        row += line;
      }
      os << row.substr(0, row.find_last_not_of(' ') + 1) << "\n";
    }
  }
  if (a.overshoot_steps.empty()) return;
  os << "  the steps past the overshoot bound on the most plants:\n";
  for (std::size_t i = 0; i < std::min(steps, a.overshoot_steps.size()); ++i) {
    const StepMiss& m = a.overshoot_steps[i];
    os << "    " << m.scenario << " " << Num(m.from, 1) << " -> " << Num(m.to, 1) << " V at " << Num(m.t, 2)
       << " s: " << m.plants << (m.plants == 1 ? " plant\n" : " plants\n");
  }
}

nlohmann::json AttributionJson(const FailureAttribution& a) {
  nlohmann::json reqs = nlohmann::json::object(), steps = nlohmann::json::array();
  for (const auto& [req, splits] : a.by_requirement) {
    nlohmann::json& list = reqs[req] = nlohmann::json::array();
    for (const KnobSplit& s : splits) {
      nlohmann::json groups = nlohmann::json::array();
      for (const KnobGroup& g : s.groups)
        groups.push_back({{"label", g.label}, {"at", g.at}, {"plants", g.plants}, {"pass_rate", g.pass_rate}});
      list.push_back({{"knob", s.knob}, {"spread", s.spread}, {"chi_square", s.chi_square}, {"groups", groups}});
    }
  }
  for (const StepMiss& m : a.overshoot_steps)
    steps.push_back({{"scenario", m.scenario}, {"t", m.t}, {"from", m.from}, {"to", m.to}, {"plants", m.plants}});
  return {{"requirements", reqs}, {"overshoot_steps", steps}};
}

}  // namespace rigmpc::app
