// The "pi", "lqr" and "lqi" parts of `rigmpc design` (JSON shape: docs/design.md; u = -K x). The
// top-level fields are the positive region's (the report's G1+/G2+ design); "negative" holds the
// other region of the gain schedule.
#include <cmath>
#include <complex>

#include "design_json.hpp"
#include "rigmpc/control/lqi.hpp"
#include "rigmpc/control/lqr.hpp"
#include "rigmpc/control/pi.hpp"

namespace rigmpc::app {
namespace {

nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json Poles(const std::array<std::complex<double>, 2>& p) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& z : p) j.push_back({{"re", z.real()}, {"im", z.imag()}, {"abs", std::abs(z)}});
  return j;
}

nlohmann::json PiRegionJson(const PiRegionDesign& d) {
  return {{"kp", d.loop.kp},
          {"Ti", d.loop.Ti},
          {"gain_margin_db", Number(d.margin.db)},
          {"phase_crossover_rad_s", Number(d.margin.phase_crossover_rad_s)},
          {"continuous_delay_gain_margin_db", Number(d.continuous_margin.db)},
          {"bandwidth_rad_s", Number(d.bandwidth_rad_s)},
          {"closed_loop_peak_db", Number(d.peak_db)},
          {"closed_loop_poles", Poles(d.poles)},
          {"plant", {{"A0", d.loop.A0}, {"tau", d.loop.tau}}}};
}

nlohmann::json PiDesignJson(const PiDesign& d) {
  nlohmann::json j = PiRegionJson(d.region[0]);
  j["negative"] = PiRegionJson(d.region[1]);
  j["sharing"] = ToString(d.sharing);
  if (d.sharing == MotorSharing::kSplit) j["motor2_fraction"] = d.motor2_fraction;
  return j;
}

nlohmann::json PiJson(const RigConfigFile& cfg) {
  const PiConfig c = ParsePiConfig(cfg.root["pi"]);
  nlohmann::json j = PiDesignJson(DesignPi(cfg.plant, c));
  j["pi_report"] = PiDesignJson(DesignPi(cfg.plant, c, c.report_kp));
  return j;
}

nlohmann::json LqrRegionJson(const LqrGains& g) {
  return {{"K", {{g.K(0)}, {g.K(1)}}}, {"P", g.P}, {"N", {g.N(0), g.N(1)}}, {"closed_loop_pole", g.closed_loop_pole}};
}

nlohmann::json LqrJson(const RigConfigFile& cfg) {
  const auto g = DesignLqr(cfg.plant, ParseLqrConfig(cfg.root["lqr"]));
  nlohmann::json j = LqrRegionJson(g[0]);
  j["negative"] = LqrRegionJson(g[1]);
  return j;
}

nlohmann::json LqiRegionJson(const LqiGains& g) {
  const std::complex<double> r4 = LqiClosedLoopResponse(g.model, g.K, g.Ki, 2.0 * 3.141592653589793 * 4.0);
  return {{"K", {{g.K(0, 0), g.K(0, 1)}, {g.K(1, 0), g.K(1, 1)}}},
          {"Ki", g.Ki},
          {"closed_loop_poles", Poles(g.poles)},
          {"model_4hz", {{"gain_db", 20.0 * std::log10(std::abs(r4))}, {"phase_deg", std::arg(r4) * 180.0 / 3.141592653589793}}}};
}

nlohmann::json LqiJson(const RigConfigFile& cfg) {
  const auto g = DesignLqi(cfg.plant, ParseLqiConfig(cfg.root["lqi"]));
  nlohmann::json j = LqiRegionJson(g[0]);
  j["negative"] = LqiRegionJson(g[1]);
  return j;
}

const DesignPart kPi{"pi", &PiJson};
const DesignPart kLqr{"lqr", &LqrJson};
const DesignPart kLqi{"lqi", &LqiJson};

}  // namespace
}  // namespace rigmpc::app
