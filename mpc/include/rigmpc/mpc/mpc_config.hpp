#pragma once
// Settings of the condensed MPC (the `mpc:` section of config/rig.yaml).

#include <array>
#include <string>

#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

enum class Motor2Penalty { kQuadratic, kL1 };

/// How the MPC's QP is written: condensed (the inputs only, dense H; condensed_mpc.hpp) or sparse
/// (states and inputs, banded; sparse_mpc.hpp, which always solves with the "sparse" backend).
enum class MpcFormulation { kCondensed, kSparse };

struct MpcConfig {
  int horizon{20};                                // N [ticks]
  MpcFormulation formulation{MpcFormulation::kCondensed};
  std::string backend{"dense"};                   // QP solver (mpc/qp_solver.hpp): dense, sparse, ipopt
  double tracking_weight{1.0};                    // q on (y - r)^2 per stage
  std::array<double, 2> input_weights{0.002, 0.04};  // R on (u - u_s)^2 (the report's 1 : 20)
  std::array<double, 2> move_weights{0.001, 0.001};  // S on (u_k - u_k-1)^2 (smoothness, R2)
  Motor2Penalty motor2_penalty{Motor2Penalty::kQuadratic};
  double l1_weight{0.05};                         // linear penalty on |u2| (kL1)
  double rate_limit{0.0};                         // |du/dt| per motor [V/s]; 0 = none
  bool soft_speed_limit{false};                   // |y| <= speed_limit + s, exact penalty on s
  double soft_limit_penalty{100.0};               // linear weight on the slack s
  bool terminal_cost{true};                       // P from the Riccati equation at stage N
  bool friction_feedforward{true};                // compensate the dead zones outside the QP
  double friction_smoothing{0.05};                // [V] of effective command
  // The relative uncertainty of the friction (a rig's dead zones differ from the identified ones,
  // and per drive or on the shaft): motor 1's inverse changes side only once the push v1 + d passes
  // this fraction of its dead zone the other way. Inside that band the sign of the push is not
  // known, and an inverse that follows it jumps by twice the dead zone: a relay that limit-cycles
  // wherever the plant's friction is smaller than the model's. 0: the side follows the push.
  double friction_uncertainty{0.0};
  // At a standstill target (the preview's largest |r| and |y_hat| both inside this band [V]) the
  // dead-zone inverse fades out in proportion: there it would only turn estimator noise into
  // +-1 V of command chatter on a shaft that stiction holds anyway. 0 = always compensate.
  double friction_standstill_band{0.05};
  // Motor 2's effective command below this is not sent: inside its dead zone it would only add
  // command activity (R5) without torque [V].
  double motor2_threshold{0.1};
  // While a delay one tick longer than the one predicted through is plausible (within three std of
  // the learnt estimate): the plan keeps a plant that slow within this margin of the reference on
  // the side it approaches from [V] (soft, with soft_limit_penalty; condensed formulation). 0 = off.
  double delay_hedge_margin{0.01};
  // The landing filter (landing_filter.hpp): a reference step is tracked as a first-order approach
  // with this time constant [s], so that a plant stronger or later than the model moves less near
  // the reference and lands within the bound more often; holds, sines and disturbance rejection
  // are unchanged. 0 = off.
  double landing_time_constant{0.0};
  double region_hysteresis{0.05};                 // speed band around 0 before the model switches [V]
  int max_iterations{0};                          // QP iteration cap; 0 = from the time budget
};

MpcConfig ParseMpcConfig(const YamlNode& node);

}  // namespace rigmpc
