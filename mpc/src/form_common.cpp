#include "rigmpc/mpc/form_common.hpp"

#include <stdexcept>
#include <string>

#include "rigmpc/model/friction.hpp"
#include "rigmpc/model/riccati.hpp"

namespace rigmpc {

InputBox EffectiveInputBox(const PlantConfig& plant, const MpcConfig& config) {
  InputBox box;
  for (std::size_t i = 0; i < 2; ++i) {
    std::tie(box.lo[i], box.hi[i]) =
        EffectiveCommandRange(plant.motors[i], config.friction_feedforward && !plant.friction_on_shaft);
    if (!(box.lo[i] < 0 && box.hi[i] > 0))
      throw std::invalid_argument("mpc: the dead zone of motor " + std::to_string(i + 1) +
                                  " leaves no command range inside the limits");
  }
  return box;
}

double TerminalWeight(const DiscreteScalarModel& m, const MpcConfig& config) {
  if (!config.terminal_cost) return config.tracking_weight;
  Eigen::MatrixXd A(1, 1), B(1, 2), Q(1, 1), R = Eigen::MatrixXd::Zero(2, 2);
  A << m.Ad;
  B << m.Bd(0), m.Bd(1);
  Q << config.tracking_weight;
  R.diagonal() << config.input_weights[0], config.input_weights[1];
  return SolveDare(A, B, Q, R).P(0, 0);
}

}  // namespace rigmpc
