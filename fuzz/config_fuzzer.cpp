// Fuzzes the YAML config readers: a whole config/rig.yaml-like file (every section's parser, as
// LoadRigConfig and the subsystems read them) and config/emulator.yaml's section. Contract: bad
// input throws ConfigError (naming file:line:col and the field); nothing else may escape, crash
// or hang, and an accepted config builds its objects.
#include <cstddef>
#include <cstdint>
#include <string>

#include "rigmpc/control/lqi.hpp"
#include "rigmpc/control/lqr.hpp"
#include "rigmpc/control/pi.hpp"
#include "rigmpc/control/supervisor.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/io/codec.hpp"
#include "rigmpc/io/io_config.hpp"
#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/mpc_config.hpp"

namespace {

template <class F>
void Try(F&& f) {
  try {
    f();
  } catch (const rigmpc::ConfigError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rigmpc;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Try([&] {
    const YamlNode root = YamlNode::LoadString(text, "fuzz.yaml");
    if (root.Has("emulator")) {
      Try([&] {
        const EmulatorConfig ec = ParseEmulatorConfig(root["emulator"]);
        try {
          RigEmulator emu(ec, 0.005);
          emu.Step(RigCommand{2.0, 1.0, 0.5, true});
          (void)emu.Measure();
        } catch (const std::invalid_argument&) {  // the documented constructor check
        }
      });
    }
    if (!root.IsMap()) return;
    root.CheckKeys({"plant", "estimator", "mpc", "pi", "lqr", "lqi", "supervisor", "io", "loop", "logger", "emulator"});
    Try([&] {
      const PlantConfig plant = ParsePlantConfig(root["plant"]);
      Try([&] {
        const EstimatorConfig ec = ParseEstimatorConfig(root["estimator"]);
        try {
          SpeedEstimator est(plant, ec);
          est.Reset(0.0);
          est.Update(1.0, true, 1.5, 0.0);
        } catch (const std::invalid_argument&) {
        }
      });
    });
    if (root.Has("supervisor")) Try([&] { (void)ParseSupervisorConfig(root["supervisor"]); });
    if (root.Has("mpc")) Try([&] { (void)ParseMpcConfig(root["mpc"]); });
    if (root.Has("pi")) Try([&] { (void)ParsePiConfig(root["pi"]); });
    if (root.Has("lqr")) Try([&] { (void)ParseLqrConfig(root["lqr"]); });
    if (root.Has("lqi")) Try([&] { (void)ParseLqiConfig(root["lqi"]); });
    Try([&] {
      const IoConfig io = IoConfigOf(root);
      FrameCodec codec(io);
      const CanFrame f = codec.EncodeCommands(RigCommand{1.0, -1.0, 0.5, true}, 7);
      (void)codec.Decode(f);
    });
    Try([&] { (void)LoggerConfigOf(root); });
  });
  return 0;
}
