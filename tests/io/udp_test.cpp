// The CAN protocol over UDP on loopback, end to end: real sockets, a rig node on a thread or as a
// `rigmpc emulate` process, the controller's plant in the tick loop.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "plant_factory.hpp"
#include "rigmpc/control/closed_loop.hpp"
#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/io/can_plant.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "udp_helpers.hpp"

namespace rigmpc {
namespace {

using namespace std::chrono_literals;
using test::EmulatorProcess;
using test::Loopback;
using test::NodeThread;
using test::Ports;

const std::string kSource = RIGMPC_SOURCE_DIR;

SimulationSetup LoadSetup() {
  return LoadSimulationSetup(kSource + "/config/rig.yaml", kSource + "/config/emulator.yaml");
}

Scenario StepAndBrake() {
  return ParseScenario(YamlNode::LoadString(R"(duration: 1.5
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.1, hold: 3.0}
  - {t: 0.9, ramp: {to: -1.0, rate: 20.0}}
brake:
  - {t: 0.0, hold: 0.0}
  - {t: 0.6, hold: 0.4}
)", "step_and_brake.yaml"), "step_and_brake");
}

// The same, held for a minute: a run that a thread kills part-way must still be running when the
// killer gets the processor on a loaded machine (a lockstep run of 1.5 s takes about 60 ms).
Scenario StepAndBrakeHeld() {
  return ParseScenario(YamlNode::LoadString(R"(duration: 60.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.1, hold: 3.0}
brake:
  - {t: 0.0, hold: 0.0}
  - {t: 0.6, hold: 0.4}
)", "step_and_brake_held.yaml"), "step_and_brake_held");
}

std::unique_ptr<CanProtocolPlant> ControllerPlant(const Ports& p, const IoConfig& io, double timeout = 0.05) {
  return std::make_unique<CanProtocolPlant>(std::make_unique<UdpTransport>(Loopback(p.controller), Loopback(p.rig)),
                                            io, 0.005, timeout);
}

TEST(UdpTransportTest, FramesCrossLoopbackAndJunkIsCounted) {
  const Ports p;
  UdpTransport a(Loopback(p.controller), Loopback(p.rig));
  UdpTransport b(Loopback(p.rig), Loopback(p.controller));
  a.Open({});
  b.Open({});
  CanFrame f;
  f.id = 0x190;
  f.len = 8;
  f.data = {1, 2, 3, 4, 5, 6, 7, 8};
  ASSERT_TRUE(a.Send(f));
  // A 15-byte datagram from another socket: not from b's peer, so dropped before it is parsed
  // (tests/security has junk from the peer itself).
  const int raw = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(p.rig);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const char junk[15] = {};
  sendto(raw, junk, sizeof(junk), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
  close(raw);
  ASSERT_TRUE(a.Send(f));
  CanFrame got;
  std::int64_t rx = 0;
  ASSERT_EQ(b.Receive(got, MonotonicNs() + 500'000'000, rx), ReceiveStatus::kFrame);
  EXPECT_EQ(got.id, 0x190U);
  EXPECT_EQ(got.data, f.data);
  EXPECT_LE(rx, MonotonicNs());
  EXPECT_GT(rx, MonotonicNs() - 1'000'000'000);
  ASSERT_EQ(b.Receive(got, MonotonicNs() + 500'000'000, rx), ReceiveStatus::kFrame);
  EXPECT_EQ(b.stats().foreign, 1);
  EXPECT_EQ(b.stats().malformed, 0);
  EXPECT_EQ(b.Receive(got, MonotonicNs() + 1'000'000, rx), ReceiveStatus::kTimeout);
}

TEST(UdpTransportTest, BindFailureNamesTheDevice) {
  const Ports p;
  UdpTransport a(Loopback(p.controller), Loopback(p.rig));
  a.Open({});
  UdpTransport b(Loopback(p.controller), Loopback(p.rig));
  try {
    b.Open({});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("udp:127.0.0.1:" + std::to_string(p.controller)), std::string::npos)
        << e.what();
  }
}

TEST(MakePlantTest, ParsesTheSpecs) {
  const RigConfigFile rig = LoadRigConfig(kSource + "/config/rig.yaml");
  RigEmulator emu(DefaultEmulatorConfig(), 0.005);
  EXPECT_EQ(MakePlant("emulator", rig, &emu)->name(), "emulator");
  EXPECT_EQ(MakePlant("udp", rig, nullptr)->name(), "udp:127.0.0.1:15701,127.0.0.1:15710");
  EXPECT_EQ(MakePlant("udp:127.0.0.1:9000,:9001", rig, nullptr)->name(), "udp:127.0.0.1:9000,127.0.0.1:9001");
  EXPECT_EQ(MakePlant("udp:,localhost:9001", rig, nullptr)->name(), "udp:127.0.0.1:15701,127.0.0.1:9001");
  EXPECT_EQ(MakePlant("can:vcan0", rig, nullptr)->name(), "can:vcan0");
  EXPECT_THROW(MakePlant("emulator", rig, nullptr), std::invalid_argument);
  EXPECT_THROW(MakePlant("udp:1.2.3.4", rig, nullptr), std::invalid_argument);
  EXPECT_THROW(MakePlant("udp:host:1,2", rig, nullptr), std::invalid_argument);
  EXPECT_THROW(MakePlant("udp::99999,", rig, nullptr), std::invalid_argument);
  EXPECT_THROW(MakePlant("can:", rig, nullptr), std::invalid_argument);
  EXPECT_THROW(MakePlant("serial:/dev/ttyS0", rig, nullptr), std::invalid_argument);
}

TEST(MakePlantTest, MissingCanInterfaceIsAnErrorNamingIt) {
  const RigConfigFile rig = LoadRigConfig(kSource + "/config/rig.yaml");
  auto plant = MakePlant("can:rigmpc-nope0", rig, nullptr);
  try {
    plant->Start();
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("can:rigmpc-nope0"), std::string::npos) << e.what();
  }
}

// Same seed, same commands -> the same samples as the in-process emulator, tick by tick.
TEST(UdpLockstep, OpenLoopSamplesMatchTheInProcessEmulator) {
  const SimulationSetup s = LoadSetup();
  const IoConfig io = IoConfigOf(LoadRigConfig(kSource + "/config/rig.yaml").root);
  RigEmulator local(s.emulator, s.plant.ts);
  EmulatorPlant reference(local);
  RigEmulator remote_emu(s.emulator, s.plant.ts);
  const Ports p;
  NodeThread node(remote_emu, p, io);
  auto plant = ControllerPlant(p, io);
  plant->Start();
  reference.Start();
  for (long k = 0; k < 600; ++k) {
    // Commands in whole mV, as the wire carries them.
    const double u1 = k < 200 ? 2.0 : (k < 400 ? 1.125 : -2.5);
    const double u2 = k < 100 ? 0.0 : (k < 300 ? 1.5 : 0.25);
    const double brake = k > 450 ? 0.3 : 0.0;
    const RigCommand cmd{u1, u2, brake, true};
    const PlantSample a = reference.Read(k);
    const PlantSample b = plant->Read(k);
    ASSERT_EQ(b.status, SampleStatus::kFresh) << "tick " << k;
    ASSERT_NEAR(a.m.speed, b.m.speed, 1e-9) << "tick " << k;
    ASSERT_EQ(a.m.pos1, b.m.pos1) << "tick " << k;
    ASSERT_EQ(a.m.pos2, b.m.pos2) << "tick " << k;
    reference.Write(k, cmd);
    plant->Write(k, cmd);
  }
  EXPECT_GT(std::abs(local.speed()), 1.0);
  plant->Stop();
  EXPECT_EQ(plant->stats().syncs, 600);
  EXPECT_EQ(plant->stats().fresh, 600);
  EXPECT_EQ(plant->codec_stats().rejected(), 0);
  // The zero command and NMT stop are on their way: give the node thread a moment.
  for (int i = 0; i < 1000 && node.node().state() != NmtState::kStopped; ++i) std::this_thread::sleep_for(1ms);
  node.Kill();
  EXPECT_EQ(node.node().stats().commands, 601);  // 600 and the zero one of Stop()
  EXPECT_EQ(node.node().stats().stale_commands, 0);
  EXPECT_EQ(node.node().state(), NmtState::kStopped);
  EXPECT_FALSE(node.node().held_command().enable);
}

struct LoopRun {
  LoopResult result;
  std::vector<TickRecord> records;
};

LoopRun RunOver(Plant& plant, const SimulationSetup& s, const Scenario& sc, ClockMode clock) {
  test::TestController controller;
  ClosedLoop loop(s.plant, s.estimator, s.supervisor, controller);
  LoopOptions opt;
  opt.clock = clock;
  opt.ts = s.plant.ts;
  VectorSink sink(static_cast<std::size_t>(sc.Ticks(s.plant.ts)) + 1000);
  LoopRun run;
  run.result = loop.Run(plant, sc, opt, sink);
  run.records = sink.records();
  return run;
}

// The closed loop through the tick loop: UDP lockstep against the in-process run.
TEST(UdpLockstep, ClosedLoopTrajectoryMatchesTheInProcessRun) {
  const SimulationSetup s = LoadSetup();
  const RigConfigFile rig = LoadRigConfig(kSource + "/config/rig.yaml");
  const Scenario sc = StepAndBrake();

  RigEmulator local(s.emulator, s.plant.ts);
  EmulatorPlant in_process(local);
  const LoopRun a = RunOver(in_process, s, sc, ClockMode::kFast);

  RigEmulator remote_emu(s.emulator, s.plant.ts);
  const Ports p;
  NodeThread node(remote_emu, p, IoConfigOf(rig.root));
  auto plant = MakePlant(p.controller_spec(), rig, nullptr, ClockMode::kLockstep);
  const LoopRun b = RunOver(*plant, s, sc, ClockMode::kLockstep);

  EXPECT_EQ(a.result.reason, StopReason::kScenarioEnd) << a.result.message;
  if (a.result.reason != StopReason::kScenarioEnd)
    for (std::size_t i = 0; i < a.records.size(); i += 2)
      std::printf("t %.3f r %.2f y %.3f y_hat %.3f d_hat %.3f u %.3f %.3f\n", a.records[i].t, a.records[i].r,
                  a.records[i].y, a.records[i].y_hat, a.records[i].d_hat, a.records[i].u1, a.records[i].u2);
  EXPECT_EQ(b.result.reason, StopReason::kScenarioEnd) << b.result.message;
  ASSERT_EQ(a.records.size(), b.records.size());
  ASSERT_EQ(b.records.size(), static_cast<std::size_t>(sc.Ticks(s.plant.ts)));
  double max_dy = 0, max_du = 0;
  for (std::size_t i = 0; i < a.records.size(); ++i) {
    ASSERT_EQ(b.records[i].sample_status, 0) << "tick " << i;
    EXPECT_DOUBLE_EQ(a.records[i].t, b.records[i].t);
    max_dy = std::max(max_dy, std::abs(a.records[i].y - b.records[i].y));
    max_du = std::max(max_du, std::abs(a.records[i].u1 - b.records[i].u1));
  }
  // The wire carries commands in whole mV: the two runs differ by that quantization only.
  EXPECT_LT(max_dy, 0.005);
  EXPECT_LT(max_du, 0.01);
  EXPECT_GT(a.records.back().y_hat, -1.5);
  std::printf("closed loop over UDP: %zu ticks, max |dy| %.2g V, max |du1| %.2g V\n", a.records.size(), max_dy,
              max_du);
}

// The realtime clock over UDP: 5 ms deadlines, the 3 ms reply timeout, the rig node on its own clock.
TEST(UdpRealtime, ARunOnTheRealtimeClockGetsItsSamples) {
  const SimulationSetup s = LoadSetup();
  const RigConfigFile rig = LoadRigConfig(kSource + "/config/rig.yaml");
  RigEmulator remote_emu(s.emulator, s.plant.ts);
  const Ports p;
  NodeThread node(remote_emu, p, IoConfigOf(rig.root), RigNodeOptions{false, 0.0, true});
  auto plant_ptr = MakePlant(p.controller_spec(), rig, nullptr, ClockMode::kRealtime);
  auto* plant = dynamic_cast<CanProtocolPlant*>(plant_ptr.get());
  ASSERT_NE(plant, nullptr);
  const Scenario sc = ParseScenario(YamlNode::LoadString("duration: 1.0\nreference:\n  - {t: 0.0, hold: 2.0}\n",
                                                         "rt.yaml"), "rt");
  const LoopRun run = RunOver(*plant, s, sc, ClockMode::kRealtime);
  EXPECT_EQ(run.result.reason, StopReason::kScenarioEnd) << run.result.message;
  EXPECT_EQ(run.records.size(), 200U);
  EXPECT_GE(plant->stats().fresh, 190) << "missing " << plant->stats().missing;
  EXPECT_GT(remote_emu.speed(), 0.5);
  std::printf("realtime over UDP: %ld of %ld samples fresh, %ld deadline misses\n", plant->stats().fresh,
              plant->stats().syncs, run.result.deadline_misses);
}

// The rig vanishes mid-run: samples go missing, the supervisor bridges bridge_ticks of them and then
// stops the run.
void ExpectStopWithinBridgeTicks(const LoopRun& run, const SimulationSetup& s, long ticks_before) {
  EXPECT_EQ(run.result.reason, StopReason::kMeasurementLost) << run.result.message;
  long first_missing = -1, first_stopping = -1;
  for (std::size_t i = 0; i < run.records.size(); ++i) {
    if (first_missing < 0 && run.records[i].sample_status != 0) first_missing = static_cast<long>(i);
    if (first_stopping < 0 && run.records[i].supervisor_state >= 2) first_stopping = static_cast<long>(i);
  }
  ASSERT_GE(first_missing, ticks_before / 2);
  ASSERT_GE(first_stopping, first_missing);
  EXPECT_LE(first_stopping - first_missing, s.supervisor.bridge_ticks) << "the stop came late";
  std::printf("rig lost at tick %ld, safe stop from tick %ld (bridge_ticks %d), run ended after %zu ticks\n",
              first_missing, first_stopping, s.supervisor.bridge_ticks, run.records.size());
}

TEST(UdpLockstep, RigNodeGoneMidRunStopsWithinBridgeTicks) {
  const SimulationSetup s = LoadSetup();
  const RigConfigFile rig = LoadRigConfig(kSource + "/config/rig.yaml");
  RigEmulator remote_emu(s.emulator, s.plant.ts);
  const Ports p;
  NodeThread node(remote_emu, p, IoConfigOf(rig.root));
  std::thread killer([&] {
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (node.node().syncs_answered() < 150 && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(100us);
    node.Kill();
  });
  auto plant = MakePlant(p.controller_spec(), rig, nullptr, ClockMode::kLockstep);
  const LoopRun run = RunOver(*plant, s, StepAndBrakeHeld(), ClockMode::kLockstep);
  killer.join();
  ExpectStopWithinBridgeTicks(run, s, 150);
}

TEST(UdpProcess, EmulateKilledMidRunStopsWithinBridgeTicks) {
  if (!std::filesystem::exists(test::RigmpcBinary())) GTEST_SKIP() << "no " << test::RigmpcBinary();
  const SimulationSetup s = LoadSetup();
  const RigConfigFile rig = LoadRigConfig(kSource + "/config/rig.yaml");
  const Ports p;
  EmulatorProcess emu({"--plant", p.rig_spec(), "--config", kSource + "/config/emulator.yaml", "--rig-config",
                       kSource + "/config/rig.yaml", "--idle-exit", "20"});
  ASSERT_TRUE(emu.WaitUntilListening()) << "rigmpc emulate did not start";
  auto plant_ptr = MakePlant(p.controller_spec(), rig, nullptr, ClockMode::kLockstep);
  auto* plant = dynamic_cast<CanProtocolPlant*>(plant_ptr.get());
  ASSERT_NE(plant, nullptr);
  std::thread killer([&] {
    // Kill -9 once the run is well under way.
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (plant->stats().fresh < 120 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(100us);
    emu.Kill(SIGKILL);
  });
  const LoopRun run = RunOver(*plant, s, StepAndBrakeHeld(), ClockMode::kLockstep);
  killer.join();
  EXPECT_EQ(emu.Wait(), 128 + SIGKILL);
  ExpectStopWithinBridgeTicks(run, s, 120);
}

// The controller vanishes: the rig node zeroes the motors 300 ms after its last heartbeat or command.
TEST(UdpLockstep, ControllerGoneZeroesTheMotorsWithin300ms) {
  const SimulationSetup s = LoadSetup();
  const IoConfig io = IoConfigOf(LoadRigConfig(kSource + "/config/rig.yaml").root);
  RigEmulator remote_emu(s.emulator, s.plant.ts);
  const Ports p;
  NodeThread node(remote_emu, p, io, RigNodeOptions{false, 0.0, true});  // realtime: the shaft runs on
  auto plant = ControllerPlant(p, io, 0.003);
  plant->Start();
  for (long k = 0; k < 100; ++k) {
    plant->Read(k);
    plant->Write(k, RigCommand{2.0, 1.0, 0.0, true});
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_FALSE(node.node().watchdog_active());
  const std::int64_t gone = MonotonicNs();
  plant->transport().Close();  // a crash: no zero command, no NMT stop
  while (!node.node().watchdog_active() && MonotonicNs() - gone < 2'000'000'000) std::this_thread::sleep_for(1ms);
  ASSERT_TRUE(node.node().watchdog_active());
  const double after_contact_ms =
      static_cast<double>(node.node().watchdog_trip_ns() - node.node().last_controller_ns()) * 1e-6;
  const double after_gone_ms = static_cast<double>(node.node().watchdog_trip_ns() - gone) * 1e-6;
  std::printf("watchdog: motors zeroed %.1f ms after the controller's last frame (%.1f ms after it went)\n",
              after_contact_ms, after_gone_ms);
  // The trip is due at exactly 300 ms; what comes on top is the node thread's wake-up on a busy machine.
  EXPECT_GE(after_contact_ms, 300.0);
  EXPECT_LE(after_contact_ms, 325.0);
  EXPECT_LE(after_gone_ms, 325.0);
  node.Kill();
  EXPECT_FALSE(node.node().held_command().enable);
  EXPECT_EQ(node.node().held_command().u1, 0.0);
  EXPECT_EQ(node.node().stats().watchdog_trips, 1);
}

TEST(UdpProcess, ControllerGoneEmulateReportsZeroedMotorsWithin300ms) {
  if (!std::filesystem::exists(test::RigmpcBinary())) GTEST_SKIP() << "no " << test::RigmpcBinary();
  const IoConfig io = IoConfigOf(LoadRigConfig(kSource + "/config/rig.yaml").root);
  const Ports p;
  EmulatorProcess emu({"--plant", p.rig_spec(), "--clock", "realtime", "--config",
                       kSource + "/config/emulator.yaml", "--rig-config", kSource + "/config/rig.yaml"});
  ASSERT_TRUE(emu.WaitUntilListening()) << "rigmpc emulate did not start";
  auto plant = ControllerPlant(p, io, 0.003);
  plant->Start();
  for (long k = 0; k < 60; ++k) {
    ASSERT_EQ(plant->Read(k).rig_status & kRigStatusWatchdog, 0);
    plant->Write(k, RigCommand{2.0, 0.0, 0.0, true});
    std::this_thread::sleep_for(5ms);
  }
  const std::int64_t gone = MonotonicNs();
  plant->transport().Close();
  // Probe with bare SYNCs from the controller's address (a SYNC is not a sign of life).
  UdpTransport probe(Loopback(p.controller), Loopback(p.rig));
  probe.Open({});
  FrameCodec codec{io};
  double zeroed_ms = -1;
  for (int i = 0; i < 200 && zeroed_ms < 0; ++i) {
    const std::uint8_t counter = codec.SyncCounter(i);
    probe.Send(codec.EncodeSync(counter));
    CanFrame f;
    std::int64_t rx = 0;
    const std::int64_t deadline = MonotonicNs() + 5'000'000;
    while (probe.Receive(f, deadline, rx) == ReceiveStatus::kFrame) {
      const DecodedFrame d = codec.Decode(f);
      if (d.kind == FrameKind::kSensors && (d.sensors.status & kRigStatusWatchdog))
        zeroed_ms = static_cast<double>(rx - gone) * 1e-6;
    }
  }
  std::printf("emulate process: motors reported zeroed %.1f ms after the controller went\n", zeroed_ms);
  EXPECT_GT(zeroed_ms, 200.0);  // the last heartbeat was at most 100 ms before
  EXPECT_LE(zeroed_ms, 330.0);  // 300 ms, the 5 ms probe period and wake-up latency
  emu.Kill(SIGTERM);
  EXPECT_EQ(emu.Wait(), 0);  // a clean exit on SIGTERM
}

// The round trip SYNC -> TPDO1 over loopback (docs/io.md quotes these figures).
TEST(UdpLatency, SyncToSensorsRoundTrip) {
  const SimulationSetup s = LoadSetup();
  const IoConfig io;
  const Ports p;
  std::unique_ptr<EmulatorProcess> proc;
  std::unique_ptr<RigEmulator> emu;
  std::unique_ptr<NodeThread> node;
  if (std::filesystem::exists(test::RigmpcBinary())) {
    proc = std::make_unique<EmulatorProcess>(std::vector<std::string>{
        "--plant", p.rig_spec(), "--config", kSource + "/config/emulator.yaml", "--rig-config",
        kSource + "/config/rig.yaml", "--idle-exit", "20"});
    ASSERT_TRUE(proc->WaitUntilListening()) << "rigmpc emulate did not start";
  } else {
    emu = std::make_unique<RigEmulator>(s.emulator, s.plant.ts);
    node = std::make_unique<NodeThread>(*emu, p, io);
  }
  // A reply may wait out another process's time slice on a loaded machine: 0.5 s before it counts
  // as lost. The figures are printed and recorded for docs/io.md, not asserted (a benchmark's job).
  auto plant = ControllerPlant(p, io, 0.5);
  plant->Start();
  constexpr int kN = 4000;
  std::vector<double> rtt_us;
  rtt_us.reserve(kN);
  for (long k = 0; k < kN; ++k) {
    const PlantSample smp = plant->Read(k);
    ASSERT_EQ(smp.status, SampleStatus::kFresh)
        << "tick " << k << ": " << plant->stats().early_replies << " replies stamped before their SYNC, "
        << plant->stats().stale_replies << " stale";
    rtt_us.push_back(static_cast<double>(smp.receive_ns - plant->last_sync_ns()) * 1e-3);
    plant->Write(k, RigCommand{0.0, 0.0, 0.0, true});
  }
  plant->Stop();
  std::sort(rtt_us.begin(), rtt_us.end());
  const double median = rtt_us[kN / 2], p99 = rtt_us[kN * 99 / 100], max = rtt_us.back();
  std::printf("UDP loopback round trip SYNC -> TPDO1 (%s, %d samples): median %.1f us, p99 %.1f us, max %.1f us\n",
              proc ? "rigmpc emulate process" : "node thread", kN, median, p99, max);
  RecordProperty("rtt_median_us", std::to_string(median));
  RecordProperty("rtt_p99_us", std::to_string(p99));
}

}  // namespace
}  // namespace rigmpc
