#pragma once
// The MPC behind the controller interface: the condensed MPC of mpc/ on the estimate, with the
// friction feedforward outside the QP (model/friction.hpp).
//
// QP outcomes: solved -> its first move; iteration cap -> the solver's best box-feasible iterate
// (status kIterationCap); infeasible or numerical failure -> the previous plan shifted by one
// stage (status kFallback). A non-finite command is never produced.

#include <memory>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/model/friction.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/condensed_mpc.hpp"

namespace rigmpc {

class MpcController final : public Controller {
 public:
  MpcController(const PlantConfig& plant, const MpcConfig& config);

  std::string_view name() const noexcept override { return "mpc"; }
  int preview_length() const noexcept override { return mpc_.horizon(); }
  bool uses_friction_model() const noexcept override { return mpc_.config().friction_feedforward; }
  void Reset(double y0) noexcept override;
  ControlOutput Compute(const ControlInput& in) noexcept override;

  const CondensedMpc& mpc() const noexcept { return mpc_; }
  CondensedMpc& mpc() noexcept { return mpc_; }
  const MpcStep& last_step() const noexcept { return *last_step_; }

 private:
  CondensedMpc mpc_;
  FrictionModel friction_;
  ControlLimits limits_;
  double last_v_[2]{};
  const MpcStep* last_step_{nullptr};
};

}  // namespace rigmpc
