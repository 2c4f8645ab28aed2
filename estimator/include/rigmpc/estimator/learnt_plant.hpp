#pragma once
// What the estimator learnt about the rig in a run, kept for the next one: the whole command delay
// and where the friction acts, each with its std, and the friction's size. A run that starts from
// it (`rigmpc run --learnt FILE`) predicts through the rig's delay and compensates its friction
// from the first tick, instead of learning them again in the first approach.
#include <string>

namespace rigmpc {

struct LearntPlant {
  double ts{0.005};                 // the sample time the delay is counted in [s], in (0, 1]
  double command_delay_ticks{0.0};  // stated + learnt [ticks], in [0, kMaxCommandDelayTicks + kMaxUnstatedDelayTicks]
  double command_delay_std{0.5};    // [ticks], in [0, kMaxUnstatedDelayTicks]
  double shaft_fraction{0.0};       // of the friction on the shaft, in [0, 1]
  double shaft_fraction_std{0.5};   // in [0, 1]
  double friction_size{1.0};        // of the config's, in [kMinFrictionScale, kMaxFrictionScale]
};

/// Reads a file written by SaveLearntPlant. Every key is required; an unknown key, a value out of
/// its physical range, a missing or unreadable file is a ConfigError naming file, line and field.
LearntPlant LoadLearntPlant(const std::string& path);
LearntPlant ParseLearntPlant(const std::string& text, const std::string& name);
/// Writes it (YAML, commented) through a temporary file renamed over `path`: a kill mid-write
/// leaves the old file whole. Throws std::runtime_error when the file cannot be written.
void SaveLearntPlant(const LearntPlant& learnt, const std::string& path);

}  // namespace rigmpc
