#include "design_json.hpp"

#include <map>
#include <stdexcept>

namespace rigmpc::app {
namespace {

std::map<std::string, DesignPartFn>& Parts() {
  static std::map<std::string, DesignPartFn> parts;
  return parts;
}

}  // namespace

DesignPart::DesignPart(std::string name, DesignPartFn fn) { Parts()[std::move(name)] = fn; }

std::vector<std::string> DesignPartNames() {
  std::vector<std::string> names;
  for (const auto& [name, fn] : Parts()) names.push_back(name);
  return names;
}

nlohmann::json DesignJson(const RigConfigFile& cfg, const std::string& which) {
  nlohmann::json out;
  if (which == "all") {
    for (const auto& [name, fn] : Parts()) out[name] = fn(cfg);
    return out;
  }
  const auto it = Parts().find(which);
  if (it == Parts().end()) {
    std::string names;
    for (const auto& n : DesignPartNames()) names += (names.empty() ? "" : ", ") + n;
    throw std::invalid_argument("design: unknown --controller '" + which + "' (known: " + names + ", all)");
  }
  out[which] = it->second(cfg);
  return out;
}

}  // namespace rigmpc::app
