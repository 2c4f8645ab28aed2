#pragma once
// --plant SPEC -> a Plant (`rigmpc run`, `compare` and `identify` call this):
//   "emulator"             the in-process emulator `in_process` (must not be null)
//   "udp:LOCAL,REMOTE"     the CAN protocol over UDP: bind LOCAL, send to REMOTE (HOST:PORT each;
//                          either may be empty, and "udp" alone takes both defaults from io.udp of
//                          config/rig.yaml: 127.0.0.1:15701 for the controller, 127.0.0.1:15710 for the rig)
//   "can:IFACE"            the CAN protocol on SocketCAN interface IFACE (can0, vcan0)
// The frame map and timing come from the `io` section of `rig`. `clock` picks the reply timeout:
// io.reply_timeout for realtime, io.lockstep_reply_timeout for lockstep and fast.
// Throws std::invalid_argument for a bad spec (exit status 2) and ConfigError for a bad io section.

#include <memory>
#include <string>

#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/plant.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::app {

std::unique_ptr<Plant> MakePlant(const std::string& spec, const RigConfigFile& rig, RigEmulator* in_process,
                                 ClockMode clock = ClockMode::kRealtime);

/// The --plant help text shared by the subcommands.
inline constexpr const char* kPlantHelp =
    "emulator (in-process), udp:LOCAL,REMOTE (HOST:PORT each, loopback defaults) or can:IFACE";

}  // namespace rigmpc::app

namespace rigmpc {
using app::MakePlant;
}  // namespace rigmpc
