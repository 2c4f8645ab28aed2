#pragma once
// rigmpc run --learnt FILE: a run starts its estimator from what the last run on the rig learnt
// (estimator/learnt_plant.hpp) and leaves what it learnt itself for the next one.
#include <iosfwd>
#include <optional>
#include <string>

#include "rigmpc/control/supervisor.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"

namespace rigmpc::app {

/// The file's values when it exists, none when it does not: the first run on a rig learns from
/// the config. A malformed file is a ConfigError, one learnt at another sample time than `ts` or in
/// a directory the run could not write it back to an std::invalid_argument: both before the run.
std::optional<LearntPlant> ReadLearnt(const std::string& path, double ts, std::ostream& log);
/// Writes what the estimator learnt, unless the run ended on a fault (a signal's included: its
/// estimates may be what the fault made of them, and the file stays as it was). A file that cannot
/// be written is a warning on `log`: the run's other results still come.
void WriteLearnt(const std::string& path, const SpeedEstimator& estimator, StopReason reason, std::ostream& out,
                 std::ostream& log);

}  // namespace rigmpc::app
