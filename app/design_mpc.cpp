// The "mpc" part of `rigmpc design`: the horizon and weights in use, and the classical margins of
// the linearised loop at the plant input per operating region (control/loop_margins.hpp), with the
// shipped estimator and any stated command delay.
#include <cmath>

#include "design_json.hpp"
#include "rigmpc/control/loop_margins.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/mpc/mpc_config.hpp"

namespace rigmpc::app {
namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json MpcJson(const RigConfigFile& cfg) {
  const MpcConfig mpc = ParseMpcConfig(cfg.root["mpc"]);
  EstimatorConfig est = ParseEstimatorConfig(cfg.root["estimator"]);
  est.friction_model = mpc.friction_feedforward;
  auto margins = [&](EstimateSource source) {
    nlohmann::json out = nlohmann::json::array();
    for (double r0 : {3.0, -3.0}) {
      const LoopMargins m = MpcLoopMargins(cfg.plant, est, mpc, r0, source);
      out.push_back({{"operating_speed", m.operating_speed},
                     {"region", m.region == Region::kPositive ? "positive" : "negative"},
                     {"gain_margin_db", Num(m.gain_margin_db)},
                     {"phase_margin_deg", Num(m.phase_margin_deg)},
                     {"delay_margin_ticks", Num(m.delay_margin_ticks)},
                     {"crossover_hz", Num(m.crossover_hz)},
                     {"phase_crossover_hz", Num(m.phase_crossover_hz)}});
    }
    return out;
  };
  return {{"horizon", mpc.horizon},
          {"tracking_weight", mpc.tracking_weight},
          {"input_weights", mpc.input_weights},
          {"move_weights", mpc.move_weights},
          {"command_delay_ticks", cfg.plant.command_delay_ticks},
          {"margins", margins(EstimateSource::kKalman)},
          {"margins_on_tachometer", margins(EstimateSource::kTachometer)},
          {"margins_note", "loop broken at motor 1's input, linearised at the operating speed with no active constraint; "
                           "margins: with the steady-state Kalman filter; margins_on_tachometer: with the speed estimate on "
                           "the tachometer and d held, as on the ticks the estimator counts as uncertain (a first approach)"}};
}

const DesignPart kPart{"mpc", &MpcJson};

}  // namespace
}  // namespace rigmpc::app
