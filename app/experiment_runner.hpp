#pragma once
// Open-loop experiments on whatever --plant names, all through one path: the plant from MakePlant
// (a fresh in-process emulator for each experiment, or the device over UDP or CAN), the tick loop
// with the supervisor armed (control/open_loop.hpp), SIGINT and SIGTERM as a safe stop, a progress
// bar, and each experiment's log as OUT/NAME.csv (t,u1,u2,y: what `identify --log` reads).

#include <string>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/model/identify_log.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"

namespace rigmpc::app {

class ExperimentRunner {
 public:
  /// `out` is the directory of the CSV logs (created when missing).
  ExperimentRunner(const RigConfigFile& rig, const SimulationSetup& setup, std::string plant, ClockMode clock,
                   std::string out);

  /// Runs the scenario (open loop) from the plant's rest state and returns the log of its fresh
  /// samples. A safe stop (overspeed, lost samples, a device fault, a signal) throws
  /// std::runtime_error saying which experiment and why, after the plant has stopped.
  IdentLog Run(const Scenario& scenario);

  /// The plant: "emulator", "udp:127.0.0.1:15701,127.0.0.1:15710", "can:can0".
  const std::string& plant_name() const noexcept { return plant_name_; }
  /// The CSV of the last Run.
  const std::string& last_csv() const noexcept { return last_csv_; }

 private:
  const RigConfigFile& rig_;
  const SimulationSetup& setup_;
  std::string plant_;
  std::string plant_name_;
  ClockMode clock_;
  std::string out_;
  std::string last_csv_;
  bool realtime_requested_{false};
};

}  // namespace rigmpc::app
