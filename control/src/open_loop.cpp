#include "rigmpc/control/open_loop.hpp"

#include <stdexcept>

#include "rigmpc/control/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"

namespace rigmpc {

OpenLoopController::OpenLoopController(const Scenario& scenario) : scenario_(scenario) {
  if (!scenario.open_loop)
    throw std::invalid_argument("scenario " + scenario.name + " has no open_loop commands (u1, u2)");
}

ControlOutput OpenLoopController::Compute(const ControlInput& in) noexcept {
  ControlOutput out;
  out.u[0] = scenario_.u1.Value(in.t);
  out.u[1] = scenario_.u2.Value(in.t);
  return out;
}

SupervisorConfig OpenLoopSupervisor(SupervisorConfig base) {
  base.tracking_error_limit = 0.0;
  return base;
}

LoopResult RunOpenLoop(Plant& plant, const Scenario& scenario, const OpenLoopSetup& setup, const LoopOptions& options,
                       RecordSink& sink) {
  OpenLoopController controller(scenario);
  ClosedLoop loop(setup.plant, setup.estimator, OpenLoopSupervisor(setup.supervisor), controller);
  return loop.Run(plant, scenario, options, sink);
}

}  // namespace rigmpc
