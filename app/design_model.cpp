// The "model" part of `rigmpc design`: eq. 3.9 and its exact ZOH, per region.
#include "design_json.hpp"
#include "rigmpc/model/linear_model.hpp"

namespace rigmpc::app {
namespace {

nlohmann::json RegionJson(const PlantConfig& plant, Region region) {
  const ScalarModel c = CombinedModel(plant, region);
  const DiscreteScalarModel d = Discretize(c, plant.ts);
  return {{"a", c.a}, {"B", {c.B(0), c.B(1)}}, {"Ts", plant.ts}, {"Ad", d.Ad}, {"Bd", {d.Bd(0), d.Bd(1)}}};
}

nlohmann::json ModelJson(const RigConfigFile& cfg) {
  nlohmann::json j = RegionJson(cfg.plant, Region::kPositive);
  j["region"] = "positive";
  j["negative"] = RegionJson(cfg.plant, Region::kNegative);
  return j;
}

const DesignPart kPart{"model", &ModelJson};

}  // namespace
}  // namespace rigmpc::app
