#include "design_json.hpp"

#include <stdexcept>

#include "rigmpc/model/linear_model.hpp"

namespace rigmpc::app {
namespace {

nlohmann::json ModelJson(const PlantConfig& plant, Region region) {
  const ScalarModel c = CombinedModel(plant, region);
  const DiscreteScalarModel d = Discretize(c, plant.ts);
  return {{"a", c.a}, {"B", {c.B(0), c.B(1)}}, {"Ts", plant.ts}, {"Ad", d.Ad}, {"Bd", {d.Bd(0), d.Bd(1)}}};
}

}  // namespace

nlohmann::json DesignJson(const RigConfigFile& cfg, const std::string& which) {
  nlohmann::json out;
  const bool all = which == "all";
  bool known = false;
  if (all || which == "model") {
    known = true;
    out["model"] = ModelJson(cfg.plant, Region::kPositive);
    out["model"]["negative"] = ModelJson(cfg.plant, Region::kNegative);
  }
  if (!known) throw std::invalid_argument("design: unknown --controller '" + which + "'");
  return out;
}

}  // namespace rigmpc::app
