// rigmpc emulate: the rig emulator as a CAN node on UDP or SocketCAN (io/rig_node.hpp), for
// hardware-in-the-loop runs of `rigmpc run --plant udp:...|can:...` from another process or machine.
#include <csignal>
#include <cstdio>
#include <iostream>

#include "command.hpp"
#include "config_search.hpp"
#include "rigmpc/io/io_config.hpp"
#include "rigmpc/io/rig_node.hpp"
#include "rigmpc/io/transport.hpp"
#include "rigmpc/io/wiring.hpp"
#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::app {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

struct EmulateOptions {
  std::string plant;
  std::string config;           // emulator.yaml next to the rig config when empty
  std::string rig_config;       // found by config_search.hpp when empty
  std::string clock = "lockstep";
  std::string wiring;           // a wiring fault file (io/wiring.hpp); empty: wired right
  double idle_exit = 0.0;
  long seed = -1;
  bool quiet = false;
};

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<EmulateOptions>();
  sub.add_option("--plant", opt->plant,
                 "where to serve: udp:LOCAL,REMOTE (this node binds LOCAL, answers REMOTE and accepts "
                 "datagrams from REMOTE only; defaults 127.0.0.1:15710 and 127.0.0.1:15701) or can:IFACE")
      ->required();
  sub.add_option("--config", opt->config, "emulator configuration (default: emulator.yaml next to the rig config)");
  sub.add_option("--rig-config", opt->rig_config,
                 std::string("rig configuration: sample time, io frame map (default: $") + kConfigEnv +
                     ", else ./config/rig.yaml, else the installed one)");
  sub.add_option("--clock", opt->clock,
                 "lockstep: advance one Ts per SYNC (the k-th SYNC is time k Ts); realtime: advance every Ts")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  sub.add_option("--idle-exit", opt->idle_exit, "exit after this many seconds without a frame from the controller (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub.add_option("--seed", opt->seed, "override the emulator's seed");
  sub.add_option("--wiring", opt->wiring,
                 "a wiring fault file for bring-up tests: a motor, the tachometer or a position counter reversed or "
                 "open (config/plants/wiring/*.yaml)");
  sub.add_flag("--quiet", opt->quiet, "no start and exit lines on stderr");
  sub.footer(
      "Example: rigmpc emulate --plant udp:127.0.0.1:15710,127.0.0.1:15701 --clock lockstep &\n"
      "         rigmpc run --plant udp:127.0.0.1:15701,127.0.0.1:15710 --clock lockstep\n"
      "The node answers SYNC with TPDO1, holds each RPDO1 command whose counter is the last SYNC's,\n"
      "sends its heartbeat every 100 ms, zeroes the motors when the controller's heartbeat or commands\n"
      "stop for 300 ms, follows NMT start/stop, and exits cleanly on SIGINT or SIGTERM. Over UDP it\n"
      "hears only REMOTE; across hosts keep the link private or firewalled (docs/io.md, Threat model).");
  return [opt] {
    ResolveConfig(opt->rig_config, &opt->config, opt->quiet);
    const RigConfigFile rig = LoadRigConfig(opt->rig_config);
    const IoConfig io = IoConfigOf(rig.root);
    EmulatorConfig ec = LoadEmulatorConfig(opt->config);
    if (opt->seed >= 0) ec.seed = static_cast<std::uint64_t>(opt->seed);
    RigEmulator emulator(ec, rig.plant.ts);
    RigNodeOptions no;
    no.lockstep = opt->clock == "lockstep";
    no.idle_exit = opt->idle_exit;
    std::unique_ptr<FrameTransport> transport = MakeTransport(opt->plant, io.udp_rig, io.udp_controller);
    const Wiring wiring = opt->wiring.empty() ? Wiring{} : LoadWiring(opt->wiring);
    if (!wiring.normal()) transport = std::make_unique<WiredTransport>(std::move(transport), wiring, io);
    RigNode node(emulator, std::move(transport), io, no);

    struct sigaction sa {};
    sa.sa_handler = OnSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);

    node.Open();
    if (!opt->quiet)
      std::fprintf(stderr, "rigmpc emulate: rig node 0x%02X on %s, %s clock, Ts %g s, emulator %s, wiring %s\n",
                   io.rig_node, node.transport().name().c_str(), opt->clock.c_str(), rig.plant.ts, opt->config.c_str(),
                   wiring.Describe().c_str());
    const RigNodeExit why = node.Run(g_stop);
    node.Close();
    if (!opt->quiet) {
      const RigNodeStats& s = node.stats();
      const CodecStats& c = node.codec_stats();
      const TransportStats& t = node.transport().stats();
      std::fprintf(stderr,
                   "rigmpc emulate: %s; %ld SYNC answered, %ld commands applied (%ld stale, %ld ignored), %ld watchdog "
                   "trips, %ld frames rejected (%ld unknown id, %ld wrong length, %ld out of range), %ld datagrams "
                   "from other senders, %ld malformed, %ld error frames dropped\n",
                   ToString(why), s.syncs, s.commands, s.stale_commands, s.ignored, s.watchdog_trips, c.rejected(),
                   c.unknown_id, c.wrong_length, c.out_of_range, t.foreign, t.malformed, t.error_frames);
    }
    if (why == RigNodeExit::kTransportError) {
      std::cerr << "rigmpc: runtime fault: " << node.transport().name() << ": device error (errno "
                << node.transport().stats().last_errno << ")\n";
      return kExitRuntimeFault;
    }
    return kExitOk;
  };
}

const Registration kRegistration{"emulate", "Serve the rig emulator as a CAN node on UDP or SocketCAN", &SetUp};

}  // namespace
}  // namespace rigmpc::app
