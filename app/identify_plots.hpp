#pragma once
// The identification figures (PNG through app/plotting.hpp): the static characteristic like the
// report's figure 1.1, and each step experiment like figures 1.2 (the whole experiment) and 1.3 (the
// step in shifted coordinates, measured against the fitted model).
#include <string>
#include <vector>

#include "rigmpc/model/identify.hpp"
#include "rigmpc/model/identify_experiment.hpp"

namespace rigmpc::app {

/// "G1+" -> "G1p", "G1-" -> "G1m": file names without shell-special characters.
std::string StepFileStem(const std::string& model_name);
/// DIR/static_motor<N>.png; returns the path.
std::string PlotStaticCharacteristic(const std::string& dir, const StaticCharacteristic& sc);
/// DIR/step_<name>.png for one step (the log it came from); returns the path.
std::string PlotStepFit(const std::string& dir, const IdentLog& log, const IdentifiedStep& step);
/// DIR/step_fits.png: every fit in shifted coordinates, one panel each; returns the path.
std::string PlotStepFits(const std::string& dir, const std::vector<const IdentLog*>& logs,
                         const std::vector<IdentifiedStep>& steps);

}  // namespace rigmpc::app
