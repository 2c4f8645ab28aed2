#pragma once
// Open-loop experiments through the tick loop: a Controller that plays an open-loop scenario's
// motor commands (Scenario::u1, u2 at the tick's time) and ignores the measurement, so that an
// identification run or a user's experiment goes through the same device IO, supervisor and safe
// stop as a closed-loop run.
//
// Compute() is real-time safe (Profile::Value does not allocate).

#include "rigmpc/control/controller.hpp"
#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/control/supervisor.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/scenario.hpp"

namespace rigmpc {

class OpenLoopController final : public Controller {
 public:
  /// Keeps a reference to the scenario (it must outlive the controller); throws
  /// std::invalid_argument when the scenario is not open loop.
  explicit OpenLoopController(const Scenario& scenario);

  std::string_view name() const noexcept override { return "open-loop"; }
  /// The estimator runs beside the experiment (for the log and the sensor checks); with the
  /// drives' static map it predicts the speed an open-loop command leads to.
  bool uses_friction_model() const noexcept override { return true; }
  void Reset(double) noexcept override {}
  ControlOutput Compute(const ControlInput& in) noexcept override;

 private:
  const Scenario& scenario_;
};

/// The supervisor for an open-loop run: every check of `base` except the tracking check (there is
/// no reference to track).
SupervisorConfig OpenLoopSupervisor(SupervisorConfig base);

/// What an open-loop run needs of the rig config: the plant section (the estimator's models, the
/// command limits, Ts), the estimator and the supervisor (its tracking check is switched off).
struct OpenLoopSetup {
  PlantConfig plant;
  EstimatorConfig estimator;
  SupervisorConfig supervisor;
};

/// Runs the scenario's commands on the plant through RunLoop: Start, one tick per Ts with the
/// supervisor's checks (overspeed, lost measurements, device faults, stop requests) and its safe
/// stop, Stop. `options.ts` is taken from the setup.
LoopResult RunOpenLoop(Plant& plant, const Scenario& scenario, const OpenLoopSetup& setup, const LoopOptions& options,
                       RecordSink& sink);

}  // namespace rigmpc
