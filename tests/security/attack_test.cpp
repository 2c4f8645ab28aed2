// The attacks on the UDP link, run over loopback against `rigmpc emulate` as a separate process
// (docs/io.md, "Threat model"). The attacker sends well-formed frames from addresses that are not
// the configured peer: 127.0.0.2 (another host) and 127.0.0.1 on another port (another process).
//   1. With no controller: NMT start, the controller's heartbeat, SYNCs and enabled 2.5/2.5 V
//      commands. The rig node must stay pre-operational and answer nothing.
//   2. During a run: commands of -2.5/-2.5 V with every counter and NMT stop to the rig; sensor
//      frames for every counter, a rig EMCY, a "stopped" rig heartbeat and a bus-off error frame to
//      the controller. The run must track its reference to the end as if nothing had been sent.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "rigmpc/control/closed_loop.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/io/can_plant.hpp"
#include "rigmpc/io/codec.hpp"
#include "udp_helpers.hpp"

namespace rigmpc {
namespace {

using namespace std::chrono_literals;
using test::EmulatorProcess;
using test::Loopback;
using test::Ports;

const std::string kSource = RIGMPC_SOURCE_DIR;

/// A UDP socket bound to `host`:`port` (0: ephemeral) that sends raw frames anywhere on loopback.
class Attacker {
 public:
  Attacker(const char* host, std::uint16_t port) : fd_(socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    inet_pton(AF_INET, host, &a.sin_addr);
    bound_ = bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) == 0;
  }
  ~Attacker() { close(fd_); }
  bool bound() const { return bound_; }
  void Send(const CanFrame& f, std::uint16_t to_port) const {
    std::uint8_t buf[kUdpFrameBytes];
    PackUdpFrame(f, std::span<std::uint8_t, kUdpFrameBytes>(buf));
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(to_port);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    sendto(fd_, buf, sizeof(buf), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&to), sizeof(to));
  }

 private:
  int fd_;
  bool bound_{false};
};

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/rigmpc_attack_" + std::to_string(getpid()) + "_" + name;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

long CountAfter(const std::string& text, const std::string& label) {
  // "..., 123 datagrams from other senders" -> 123
  const std::size_t at = text.find(label);
  if (at == std::string::npos) return -1;
  std::size_t begin = text.rfind(' ', at - 2);
  begin = begin == std::string::npos ? 0 : begin + 1;
  return std::stol(text.substr(begin, at - 1 - begin));
}

EmulatorProcess StartEmulate(const Ports& p, const std::string& stderr_path) {
  return EmulatorProcess({"--plant", p.rig_spec(), "--clock", "lockstep", "--config", kSource + "/config/emulator.yaml",
                          "--rig-config", kSource + "/config/rig.yaml", "--idle-exit", "20"},
                         stderr_path);
}

TEST(UdpAttack, WithNoControllerForgedFramesNeverStartTheRig) {
  if (!std::filesystem::exists(test::RigmpcBinary())) GTEST_SKIP() << "no " << test::RigmpcBinary();
  const IoConfig io;
  const Ports p;
  const std::string log = TempPath("no_controller.txt");
  EmulatorProcess emu = StartEmulate(p, log);
  ASSERT_TRUE(emu.WaitUntilListening()) << "rigmpc emulate did not start";
  // Listens where the rig node sends: what a controller at the configured address would hear.
  UdpTransport observer(Loopback(p.controller), Loopback(p.rig));
  observer.Open({});
  const Attacker other_host("127.0.0.2", p.controller);   // the controller's port on another address
  const Attacker other_process("127.0.0.1", 0);           // the controller's address, another port
  ASSERT_TRUE(other_host.bound()) << "cannot bind 127.0.0.2";
  FrameCodec codec{io};
  long sensors_heard = 0, operational_heard = 0, frames_sent = 0;
  double max_speed = 0;
  for (long k = 0; k < 50; ++k) {   // 0.25 s of lockstep ticks
    for (const Attacker* a : {&other_host, &other_process}) {
      if (k % 10 == 0) {
        a->Send(codec.EncodeNmt(NmtCommand::kStart, io.rig_node), p.rig);
        a->Send(codec.EncodeHeartbeat(io.controller_node, NmtState::kOperational), p.rig);
        frames_sent += 2;
      }
      a->Send(codec.EncodeSync(codec.SyncCounter(k)), p.rig);
      a->Send(codec.EncodeCommands(RigCommand{2.5, 2.5, 0.0, true}, codec.SyncCounter(k)), p.rig);
      frames_sent += 2;
    }
    CanFrame f;
    std::int64_t rx = 0;
    const std::int64_t until = MonotonicNs() + 5'000'000;
    while (observer.Receive(f, until, rx) == ReceiveStatus::kFrame) {
      const DecodedFrame d = codec.Decode(f);
      if (d.kind == FrameKind::kSensors) {
        ++sensors_heard;
        max_speed = std::max(max_speed, std::abs(d.sensors.speed));
      }
      if (d.kind == FrameKind::kHeartbeat && d.state == NmtState::kOperational) ++operational_heard;
    }
  }
  emu.Kill(SIGTERM);
  EXPECT_EQ(emu.Wait(), 0);
  const std::string summary = ReadText(log);
  std::printf("attack with no controller: %ld forged frames sent; the rig node: %s", frames_sent, summary.c_str());
  EXPECT_EQ(sensors_heard, 0) << "the rig answered a forged SYNC (max |speed| " << max_speed << " V)";
  EXPECT_EQ(operational_heard, 0) << "a forged NMT start made the rig operational";
  EXPECT_NE(summary.find("0 SYNC answered, 0 commands applied"), std::string::npos) << summary;
  EXPECT_EQ(CountAfter(summary, "datagrams from other senders"), frames_sent) << summary;
}

// Floods forged frames at both ends until `stop`; counts what it sent.
void Flood(const Ports& p, const IoConfig& io, const std::atomic<bool>& stop, std::atomic<long>& sent) {
  const Attacker other_host("127.0.0.2", 0);
  const Attacker other_process("127.0.0.1", 0);
  FrameCodec codec{io};
  SensorPayload fake_sensors;   // a shaft at rest, whatever it does
  std::uint8_t counter = 1;
  while (!stop.load()) {
    for (const Attacker* a : {&other_host, &other_process}) {
      for (int i = 0; i < 8; ++i, counter = static_cast<std::uint8_t>(counter % 240 + 1)) {
        a->Send(codec.EncodeCommands(RigCommand{-2.5, -2.5, 0.0, true}, counter), p.rig);
        fake_sensors.sync = counter;
        a->Send(codec.EncodeSensors(fake_sensors), p.controller);
      }
      a->Send(codec.EncodeNmt(NmtCommand::kStop, io.rig_node), p.rig);
      a->Send(codec.EncodeHeartbeat(io.rig_node, NmtState::kStopped), p.controller);
      a->Send(codec.EncodeEmcy(EmcyPayload{0x3210, 0x81, {}}), p.controller);
      CanFrame bus_off;
      bus_off.id = kCanErrFlag | kCanErrBusOff;
      bus_off.len = 8;
      a->Send(bus_off, p.controller);
      sent += 20;
    }
    std::this_thread::sleep_for(200us);
  }
}

TEST(UdpAttack, DuringARunForgedFramesChangeNothing) {
  if (!std::filesystem::exists(test::RigmpcBinary())) GTEST_SKIP() << "no " << test::RigmpcBinary();
  const RigConfigFile rig = LoadRigConfig(kSource + "/config/rig.yaml");
  const SimulationSetup setup = LoadSimulationSetup(rig, kSource + "/config/emulator.yaml");
  const IoConfig io = IoConfigOf(rig.root);
  const Ports p;
  const std::string log = TempPath("during_run.txt");
  EmulatorProcess emu = StartEmulate(p, log);
  ASSERT_TRUE(emu.WaitUntilListening()) << "rigmpc emulate did not start";

  CanProtocolPlant plant(std::make_unique<UdpTransport>(Loopback(p.controller), Loopback(p.rig)), io, setup.plant.ts,
                         io.lockstep_reply_timeout);
  std::unique_ptr<Controller> controller = MakeController("mpc", rig);
  ClosedLoop loop(setup.plant, setup.estimator, setup.supervisor, *controller);
  const Scenario sc = ParseScenario(
      YamlNode::LoadString("duration: 2.0\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.1, hold: 3.0}\n", "r3.yaml"),
      "r3");
  LoopOptions opt;
  opt.clock = ClockMode::kLockstep;
  opt.ts = setup.plant.ts;
  VectorSink sink(static_cast<std::size_t>(sc.Ticks(setup.plant.ts)) + 1000);

  std::atomic<bool> stop{false};
  std::atomic<long> sent{0};
  std::thread attacker([&] { Flood(p, io, stop, sent); });
  const LoopResult result = loop.Run(plant, sc, opt, sink);
  stop = true;
  attacker.join();
  emu.Kill(SIGTERM);
  EXPECT_EQ(emu.Wait(), 0);
  const std::string summary = ReadText(log);

  EXPECT_EQ(result.reason, StopReason::kScenarioEnd) << result.message;
  double worst = 0;
  for (const TickRecord& r : sink.records())
    if (r.t >= 1.0) worst = std::max(worst, std::abs(r.y - r.r));
  const TransportStats& t = plant.transport().stats();
  std::printf("attack during a run: %ld forged datagrams; the controller dropped %ld from other senders, took %ld of "
              "%ld samples; worst |y - r| after 1 s %.3f V\nthe rig node: %s",
              sent.load(), t.foreign, plant.stats().fresh, plant.stats().syncs, worst, summary.c_str());
  EXPECT_LT(worst, 0.1) << "the shaft did not hold r = 3 V";
  EXPECT_EQ(plant.stats().fresh, plant.stats().syncs);
  EXPECT_GT(t.foreign, sent.load() / 4);   // about half the flood is aimed at each side
  EXPECT_EQ(t.error_frames, 0);   // the forged error frames never got past the sender check
  EXPECT_EQ(plant.stats().emcy, 0);
  EXPECT_EQ(plant.stats().non_operational_heartbeats, 0);
  EXPECT_GT(CountAfter(summary, "datagrams from other senders"), sent.load() / 4) << summary;
  EXPECT_NE(summary.find("(0 stale"), std::string::npos) << summary;
}

}  // namespace
}  // namespace rigmpc
