#include "plant_factory.hpp"

#include <stdexcept>

#include "rigmpc/io/can_plant.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/io/io_config.hpp"
#include "rigmpc/io/transport.hpp"

namespace rigmpc::app {

std::unique_ptr<Plant> MakePlant(const std::string& spec, const RigConfigFile& rig, RigEmulator* in_process,
                                 ClockMode clock) {
  if (spec == "emulator") {
    if (in_process == nullptr) throw std::invalid_argument("--plant emulator needs the in-process emulator");
    return std::make_unique<EmulatorPlant>(*in_process);
  }
  if (spec == "udp" || spec.rfind("udp:", 0) == 0 || spec.rfind("can:", 0) == 0) {
    const IoConfig io = IoConfigOf(rig.root);
    auto transport = MakeTransport(spec, io.udp_controller, io.udp_rig);
    const double timeout = clock == ClockMode::kRealtime ? io.reply_timeout : io.lockstep_reply_timeout;
    return std::make_unique<CanProtocolPlant>(std::move(transport), io, rig.plant.ts, timeout);
  }
  throw std::invalid_argument(std::string("--plant must be ") + kPlantHelp + ", got '" + spec + "'");
}

}  // namespace rigmpc::app
