#include "metrics_json.hpp"

#include <cmath>

namespace rigmpc::app {
namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

nlohmann::json MetricsJson(const RunMetrics& m) {
  nlohmann::json steps = nlohmann::json::array(), brakes = nlohmann::json::array(), sines = nlohmann::json::array();
  for (const StepMetric& s : m.steps)
    steps.push_back({{"t", s.t},
                     {"from", s.from},
                     {"to", s.to},
                     {"settling_s", Num(s.settling_s)},
                     {"overshoot_pct", Num(s.overshoot_pct)},
                     {"bound_s", Num(s.bound_s)},
                     {"settling_ratio", Num(s.settling_ratio)}});
  for (const BrakeMetric& b : m.brakes)
    brakes.push_back({{"t", b.t},
                      {"from", b.from},
                      {"to", b.to},
                      {"r", b.r},
                      {"ramp", b.ramp},
                      {"recovery_s", Num(b.recovery_s)},
                      {"peak_dev", Num(b.peak_dev)}});
  for (const SineMetric& s : m.sines)
    sines.push_back({{"t", s.t},
                     {"offset", s.offset},
                     {"amplitude", s.amplitude},
                     {"freq_hz", s.freq_hz},
                     {"periods", s.periods},
                     {"gain_db", Num(s.gain_db)},
                     {"phase_deg", Num(s.phase_deg)}});
  return {{"steps", steps},
          {"brakes", brakes},
          {"sines", sines},
          {"motor2_share_steady", Num(m.motor2_share_steady)},
          {"motor2_share_headroom", Num(m.motor2_share_headroom)},
          {"motor2_share_overall", Num(m.motor2_share_overall)},
          {"u_tv_per_s", Num(m.u_tv_per_s)},
          {"u_tv_per_s_overall", Num(m.u_tv_per_s_overall)},
          {"rms_error_steady", Num(m.rms_error_steady)},
          {"steady_s", m.steady_s}};
}

}  // namespace rigmpc::app
