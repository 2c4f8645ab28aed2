#pragma once
// One closed loop's estimator and supervisor, built the one way every caller needs: the estimator
// works in the controller's inputs (its friction model on exactly when the controller inverts the
// friction), the supervisor knows the plant's command limits and sample time. Run() is RunLoop with
// them. Setup time only (it allocates); the loop itself is RunLoop's.

#include "rigmpc/control/controller.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/control/supervisor.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {

class ClosedLoop {
 public:
  ClosedLoop(const PlantConfig& plant, const EstimatorConfig& estimator, const SupervisorConfig& supervisor,
             Controller& controller);

  /// RunLoop on `plant` with this loop's parts; options.ts is the plant config's sample time.
  LoopResult Run(Plant& plant, const Scenario& scenario, LoopOptions options, RecordSink& sink);

  SpeedEstimator& estimator() noexcept { return estimator_; }
  Supervisor& supervisor() noexcept { return supervisor_; }

 private:
  static EstimatorConfig InControllerInputs(EstimatorConfig config, const Controller& controller);

  Controller& controller_;
  double ts_;
  SpeedEstimator estimator_;
  Supervisor supervisor_;
};

}  // namespace rigmpc
