#pragma once
// rigmpc run --learnt FILE: a run starts its estimator from what the last run on the rig learnt
// (estimator/learnt_plant.hpp) and leaves what it learnt itself for the next one.
#include <iosfwd>
#include <optional>
#include <string>

#include "rigmpc/control/supervisor.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"

namespace rigmpc::app {

/// The file's values when it exists (a malformed one is a ConfigError), none when it does not:
/// the first run on a rig learns from the config.
std::optional<LearntPlant> ReadLearnt(const std::string& path, std::ostream& log);
/// Writes what the estimator learnt, unless the run ended on a fault (its estimates may be what
/// the fault made of them: the file stays as it was).
void WriteLearnt(const std::string& path, const SpeedEstimator& estimator, StopReason reason, std::ostream& out);

}  // namespace rigmpc::app
