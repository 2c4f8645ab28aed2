#pragma once
// Classical stability margins of the MPC loop, linearised at a steady operating point where no
// constraint is active (`rigmpc design --controller mpc`).
//
// Around the point (speed = reference = r0, d = 0) the unconstrained QP's first move is affine in
// the estimate, the disturbance and the last move, v = Kx x0 + Kd d + Kv v_prev + c; the gains are
// taken from the MPC itself by perturbation. With the steady-state Kalman filter (nominal gain) and
// the prediction through a stated command delay, that is an LTI controller from the tachometer y to
// motor 1's effective command v1 (motor 2 is below its threshold there, so it sends nothing). The
// loop is broken at the plant input: L(z) = -C(z) P(z), P(z) = z^-D Bd1 / (z - Ad) the region's
// model with the stated delay D; on z = exp(j w Ts) for 0 < w < pi / Ts:
//   gain margin   1 / |L| where the phase of L crosses -180 deg (the smallest, in dB)
//   phase margin  180 deg + arg L where |L| crosses 1 (the smallest)
//   delay margin  the phase margin over the crossover frequency, in ticks: the extra delay the loop
//                 tolerates before it loses stability.
// With EstimateSource::kTachometer the estimator's speed is the measurement and its d is held (a
// gain of [1, 0]): the loop of the ticks the estimator counts as uncertain (a command step, a drive
// braking while the speed changes: docs/estimator.md), where the speed estimate follows the
// tachometer, as in a first approach, and the MPC acts on the measurement at its own bandwidth.

#include <vector>

#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/mpc_config.hpp"

namespace rigmpc {

struct LoopMargins {
  double operating_speed{};
  Region region{Region::kPositive};
  double gain_margin_db{};      // +inf when the phase never crosses -180 deg
  double phase_margin_deg{};
  double crossover_hz{};        // where |L| = 1
  double delay_margin_ticks{};
  double phase_crossover_hz{};  // NaN when none
};

enum class EstimateSource { kKalman, kTachometer };

/// The margins at operating speed r0 (its sign picks the region). Throws std::invalid_argument
/// when a constraint is active there (no linearisation) or the config is bad.
LoopMargins MpcLoopMargins(const PlantConfig& plant, const EstimatorConfig& estimator, const MpcConfig& mpc,
                           double r0, EstimateSource source = EstimateSource::kKalman);

}  // namespace rigmpc
