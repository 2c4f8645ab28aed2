#include "rigmpc/control/closed_loop.hpp"

namespace rigmpc {

EstimatorConfig ClosedLoop::InControllerInputs(EstimatorConfig config, const Controller& controller) {
  config.friction_model = controller.uses_friction_model();
  return config;
}

ClosedLoop::ClosedLoop(const PlantConfig& plant, const EstimatorConfig& estimator, const SupervisorConfig& supervisor,
                       Controller& controller)
    : controller_(controller),
      ts_(plant.ts),
      estimator_(plant, InControllerInputs(estimator, controller)),
      supervisor_(supervisor, CommandLimits(plant), plant.ts) {}

LoopResult ClosedLoop::Run(Plant& plant, const Scenario& scenario, LoopOptions options, RecordSink& sink) {
  options.ts = ts_;
  return RunLoop(plant, estimator_, controller_, supervisor_, scenario, options, sink);
}

}  // namespace rigmpc
