#pragma once
// The rig's hard limits: no config file, scenario, `--set` override or frame map may exceed them.
// The loaders check them at load (an error names file, line, column and key); the supervisor and
// the rig node enforce them again at run time, so that code which builds its configs by hand is
// held to them too.

namespace rigmpc {

/// |command| of each motor [V]: the drives' rating (plant.motors[i].command_limits, the RPDO1
/// u1/u2 field range).
inline constexpr double kDriveRating = 2.5;
/// Feasible |speed| [V]: the shaft saturates near it (report, figure 1.1; R1). Bounds
/// plant.speed_limit and every scenario reference.
inline constexpr double kSpeedLimit = 6.5;
/// |speed| a sample can read [V]: bounds supervisor.max_sample_speed, and with it the overspeed.
inline constexpr double kTachometerRange = 10.0;
/// |brake command| [V] the wire may carry (the RPDO1 brake field range).
inline constexpr double kBrakeRating = 10.0;
/// |brake command| [V] a scenario or an operator may give; more is a typo, not an experiment.
inline constexpr double kBrakeCommandMax = 5.0;
/// A safe stop ends within this [s]: supervisor.max_stop_time may shorten it, never lengthen it.
inline constexpr double kMaxStopTime = 1.0;
/// A config, scenario or emulator file larger than this is refused before it is parsed [bytes].
inline constexpr long kMaxInputFileBytes = 1L << 20;

}  // namespace rigmpc
