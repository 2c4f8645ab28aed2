// The CAN protocol logic of both ends against an in-memory transport: what is sent when, which
// frames are served, and that rejected frames are never applied.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>

#include "fake_transport.hpp"
#include "rigmpc/io/can_plant.hpp"
#include "rigmpc/io/rig_node.hpp"
#include "rigmpc/model/emulator_config.hpp"

namespace rigmpc {
namespace {

using test::FakeTransport;
using test::Frame;

// A plant whose fake rig answers NMT start with an operational heartbeat and each SYNC with a TPDO1.
struct PlantFixture : ::testing::Test {
  PlantFixture() {
    auto t = std::make_unique<FakeTransport>();
    fake = t.get();
    fake->responder = [this](const CanFrame& f, FakeTransport& tr) {
      if (f.id == 0x000 && f.data[0] == 0x01) tr.Inject(Frame(0x710, {0x05}));
      if (f.id == 0x080 && answer) {
        for (const CanFrame& extra : before_reply) tr.Inject(extra);
        before_reply.clear();
        tr.Inject(rig_codec.EncodeSensors(SensorPayload{1.25, 10, -10, 0, f.data[0]}));
      }
    };
    plant = std::make_unique<CanProtocolPlant>(std::move(t), IoConfig{}, 0.005, 0.002);
  }
  FakeTransport* fake{};
  FrameCodec rig_codec{IoConfig{}};
  bool answer{true};
  std::vector<CanFrame> before_reply;
  std::unique_ptr<CanProtocolPlant> plant;
};

TEST_F(PlantFixture, StartSendsHeartbeatAndNmtStartAndFiltersTheRigsFrames) {
  plant->Start();
  ASSERT_GE(fake->sent.size(), 2U);
  EXPECT_EQ(fake->sent[0].id, 0x701U);
  EXPECT_EQ(fake->sent[1].id, 0x000U);
  EXPECT_EQ(fake->sent[1].data[0], 0x01);
  EXPECT_EQ(fake->sent[1].data[1], 0x10);
  EXPECT_EQ(fake->filters, (std::vector<std::uint32_t>{0x190, 0x710, 0x090}));
  EXPECT_EQ(plant->rig_state(), NmtState::kOperational);
}

TEST_F(PlantFixture, ReadSendsSyncAndTakesTheMatchingReply) {
  plant->Start();
  fake->sent.clear();
  // A stale TPDO1 (echo of another tick) first: skipped.
  before_reply.push_back(rig_codec.EncodeSensors(SensorPayload{9.0, 0, 0, 0, 100}));
  const PlantSample s = plant->Read(4);
  ASSERT_EQ(s.status, SampleStatus::kFresh);
  EXPECT_EQ(fake->sent[0].id, 0x080U);
  EXPECT_EQ(fake->sent[0].data[0], 5);  // counter of tick 4
  EXPECT_EQ(s.m.speed, 1.25);
  EXPECT_EQ(s.m.pos1, 10);
  EXPECT_EQ(s.m.pos2, -10);
  EXPECT_DOUBLE_EQ(s.m.t, 0.02);
  EXPECT_EQ(plant->stats().stale_replies, 1);
  plant->Write(4, RigCommand{1.5, -0.25, 0.8, true});
  const CanFrame& cmd = fake->sent.back();
  EXPECT_EQ(cmd.id, 0x210U);
  EXPECT_EQ(cmd.data[7], 5);
  EXPECT_EQ(cmd.data[0], 0xDC);
}

TEST_F(PlantFixture, NoReplyIsAMissingSampleAndABadOneIsInvalid) {
  plant->Start();
  answer = false;
  EXPECT_EQ(plant->Read(0).status, SampleStatus::kMissing);
  answer = true;
  // A TPDO1 with a speed beyond range and the right echo: rejected, the sample is invalid.
  fake->responder = [](const CanFrame& f, FakeTransport& tr) {
    if (f.id == 0x080) tr.Inject(Frame(0x190, {0x00, 0x80, 0, 0, 0, 0, 0, f.data[0]}));
  };
  const PlantSample s = plant->Read(1);
  EXPECT_EQ(s.status, SampleStatus::kInvalid);
  EXPECT_EQ(plant->codec_stats().out_of_range, 1);
  EXPECT_EQ(plant->stats().missing, 1);
  EXPECT_EQ(plant->stats().invalid, 1);
  EXPECT_TRUE(plant->fault().empty());
}

TEST_F(PlantFixture, EmcyIsAFault) {
  plant->Start();
  before_reply.push_back(Frame(0x090, {0x10, 0x32, 0x81, 0, 0, 0, 0, 0}));
  EXPECT_EQ(plant->Read(0).status, SampleStatus::kFresh);
  EXPECT_NE(plant->fault().find("EMCY 0x3210"), std::string::npos) << plant->fault();
}

TEST_F(PlantFixture, OneNonOperationalHeartbeatIsCountedNotAFault) {
  // One spurious (or forged) heartbeat followed by the rig's own operational one: no stop.
  plant->Start();
  before_reply.push_back(Frame(0x710, {0x04}));
  plant->Read(0);
  before_reply.push_back(Frame(0x710, {0x05}));
  plant->Read(1);
  const std::int64_t until = MonotonicNs() + 300'000'000;   // past io.rig_state_persistence
  for (long k = 2; MonotonicNs() < until; ++k) {
    if (k % 20 == 0) before_reply.push_back(Frame(0x710, {0x05}));
    plant->Read(k);
  }
  EXPECT_TRUE(plant->fault().empty()) << plant->fault();
  EXPECT_EQ(plant->stats().non_operational_heartbeats, 1);
}

TEST_F(PlantFixture, RigLeavingOperationalForThePersistenceTimeIsAFault) {
  plant->Start();
  const std::int64_t left = MonotonicNs();
  std::int64_t faulted = 0;
  for (long k = 0; faulted == 0 && MonotonicNs() - left < 1'000'000'000; ++k) {
    if (k % 20 == 0) before_reply.push_back(Frame(0x710, {0x04}));   // the rig says stopped, again and again
    plant->Read(k);
    if (!plant->fault().empty()) faulted = MonotonicNs();
  }
  ASSERT_NE(faulted, 0);
  EXPECT_NE(plant->fault().find("left the operational state (now stopped) for"), std::string::npos) << plant->fault();
  EXPECT_GE(static_cast<double>(faulted - left) * 1e-9, IoConfig{}.rig_state_persistence);
  EXPECT_LT(static_cast<double>(faulted - left) * 1e-9, IoConfig{}.rig_state_persistence + 0.1);
}

TEST_F(PlantFixture, BusOffIsAFaultUnlessRestartedInTime) {
  plant->Start();
  before_reply.push_back(Frame(kCanErrFlag | kCanErrBusOff, {0, 0, 0, 0, 0, 0, 0, 0}));
  plant->Read(0);
  EXPECT_TRUE(plant->bus_off());
  before_reply.push_back(Frame(kCanErrFlag | kCanErrRestarted, {0, 0, 0, 0, 0, 0, 0, 0}));
  plant->Read(1);
  EXPECT_FALSE(plant->bus_off());
  EXPECT_EQ(plant->stats().restarts, 1);
  EXPECT_TRUE(plant->fault().empty());
  before_reply.push_back(Frame(kCanErrFlag | kCanErrBusOff, {0, 0, 0, 0, 0, 0, 0, 0}));
  plant->Read(2);
  const std::int64_t until = MonotonicNs() + 150'000'000;
  while (MonotonicNs() < until) plant->Read(3);
  EXPECT_NE(plant->fault().find("bus-off"), std::string::npos) << plant->fault();
}

TEST_F(PlantFixture, StopSendsAZeroDisabledCommandAndNmtStopOnce) {
  plant->Start();
  plant->Read(7);
  fake->sent.clear();
  plant->Stop();
  ASSERT_EQ(fake->sent.size(), 2U);
  EXPECT_EQ(fake->sent[0].id, 0x210U);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(fake->sent[0].data[static_cast<std::size_t>(i)], 0) << i;
  EXPECT_EQ(fake->sent[0].data[7], 8);
  EXPECT_EQ(fake->sent[1].id, 0x000U);
  EXPECT_EQ(fake->sent[1].data[0], 0x02);
  plant->Stop();
  EXPECT_EQ(fake->sent.size(), 2U);
}

TEST(PlantStart, NoRigIsAnErrorNamingTheDevice) {
  IoConfig io;
  io.start_timeout = 0.05;
  CanProtocolPlant plant(std::make_unique<FakeTransport>(), io, 0.005, 0.002);
  try {
    plant.Start();
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("fake: rig node 0x10 did not become operational"), std::string::npos)
        << e.what();
  }
}

// The rig node's side.
struct NodeFixture : ::testing::Test {
  NodeFixture() : emu(DefaultEmulatorConfig(), 0.005) {
    auto t = std::make_unique<FakeTransport>();
    fake = t.get();
    node = std::make_unique<RigNode>(emu, std::move(t), IoConfig{}, RigNodeOptions{});
    node->Open();
  }
  void Deliver(const CanFrame& f) {
    fake->Inject(f);
    node->Poll(0);
  }
  RigEmulator emu;
  FakeTransport* fake{};
  std::unique_ptr<RigNode> node;
  FrameCodec codec{IoConfig{}};
};

TEST_F(NodeFixture, PdosOnlyWhenOperational) {
  EXPECT_EQ(node->state(), NmtState::kPreOperational);
  EXPECT_EQ(fake->sent.back().id, 0x710U);
  EXPECT_EQ(fake->filters, (std::vector<std::uint32_t>{0x080, 0x210, 0x000, 0x701}));
  fake->sent.clear();
  Deliver(codec.EncodeSync(1));
  EXPECT_TRUE(fake->sent.empty());
  Deliver(codec.EncodeHeartbeat(0x01, NmtState::kOperational));
  Deliver(codec.EncodeNmt(NmtCommand::kStart, 0x10));
  EXPECT_EQ(node->state(), NmtState::kOperational);
  EXPECT_EQ(fake->sent.back().id, 0x710U);
  EXPECT_EQ(fake->sent.back().data[0], 0x05);
  Deliver(codec.EncodeSync(1));
  ASSERT_EQ(fake->sent.back().id, 0x190U);
  EXPECT_EQ(fake->sent.back().data[7], 1);
  EXPECT_EQ(fake->sent.back().data[6], kRigStatusDisabled);
  Deliver(codec.EncodeNmt(NmtCommand::kStop, 0x00));   // broadcast
  EXPECT_EQ(node->state(), NmtState::kStopped);
  Deliver(codec.EncodeNmt(NmtCommand::kStart, 0x11));  // another node
  EXPECT_EQ(node->state(), NmtState::kStopped);
}

TEST_F(NodeFixture, RejectedCommandsAreNeverApplied) {
  Deliver(codec.EncodeHeartbeat(0x01, NmtState::kOperational));
  Deliver(codec.EncodeNmt(NmtCommand::kStart, 0x10));
  Deliver(codec.EncodeSync(1));
  Deliver(codec.EncodeCommands(RigCommand{1.5, 0.5, 0.0, true}, 1));
  EXPECT_EQ(node->held_command().u1, 1.5);
  Deliver(Frame(0x210, {0x11, 0x27, 0, 0, 0, 0, 1, 1}));  // u1 = 10.001 V: out of range
  Deliver(Frame(0x210, {0xFF, 0x00, 0, 0, 0, 0, 1}));     // 7 bytes
  EXPECT_EQ(node->held_command().u1, 1.5);
  EXPECT_EQ(node->held_command().u2, 0.5);
  EXPECT_EQ(node->codec_stats().out_of_range, 1);
  EXPECT_EQ(node->codec_stats().wrong_length, 1);
  EXPECT_EQ(node->stats().commands, 1);
}

TEST_F(NodeFixture, LockstepAdvancesOneTsPerSyncAfterTheFirst) {
  Deliver(codec.EncodeHeartbeat(0x01, NmtState::kOperational));
  Deliver(codec.EncodeNmt(NmtCommand::kStart, 0x10));
  Deliver(codec.EncodeSync(1));
  EXPECT_DOUBLE_EQ(emu.time(), 0.0);
  Deliver(codec.EncodeCommands(RigCommand{2.5, 2.5, 0.0, true}, 1));
  Deliver(codec.EncodeHeartbeat(0x01, NmtState::kOperational));
  Deliver(codec.EncodeSync(2));
  EXPECT_NEAR(emu.time(), 0.005, 1e-12);
  Deliver(codec.EncodeSync(3));
  EXPECT_NEAR(emu.time(), 0.010, 1e-12);
  EXPECT_GT(emu.speed(), 0.0);
}

// A rig node with a 0.3 s idle timeout, run until it ends or a guard stops it after 0.6 s;
// `responder` answers each frame it sends.
struct IdleRun {
  RigNodeExit exit{RigNodeExit::kStopRequest};
  std::uint64_t received{};
};
IdleRun RunIdleNode(std::function<void(const CanFrame&, FakeTransport&)> responder) {
  RigEmulator emu(DefaultEmulatorConfig(), 0.005);
  auto t = std::make_unique<FakeTransport>();
  t->responder = std::move(responder);
  FakeTransport* fake = t.get();
  RigNodeOptions opt;
  opt.idle_exit = 0.3;
  RigNode node(emu, std::move(t), IoConfig{}, opt);
  node.Open();
  std::atomic<bool> stop{false};
  std::thread guard([&] {
    for (int i = 0; i < 60 && !stop.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    stop.store(true);
  });
  IdleRun r;
  r.exit = node.Run(stop);
  stop.store(true);
  guard.join();
  r.received = fake->stats().received;
  return r;
}

TEST(RigNodeIdle, ANodeThatHearsOnlyItselfStillTimesOut) {
  // Its peer address its own: every heartbeat it sends comes back. Only a controller's frames
  // count as activity, so the idle timeout still ends Run() before the guard does.
  const IdleRun r = RunIdleNode([](const CanFrame& f, FakeTransport& self) { self.Inject(f); });
  EXPECT_EQ(r.exit, RigNodeExit::kIdle);
  EXPECT_GE(r.received, 3u);  // its own heartbeats did come back
}

TEST(RigNodeIdle, AControllersHeartbeatKeepsItServing) {
  // The controller answers each of the node's heartbeats (every 0.1 s) with its own: the idle
  // timeout never runs out, and the guard's stop request ends Run().
  const FrameCodec codec{IoConfig{}};
  const IdleRun r = RunIdleNode([&codec](const CanFrame& f, FakeTransport& self) {
    if (f.id == 0x710) self.Inject(codec.EncodeHeartbeat(0x01, NmtState::kOperational));
  });
  EXPECT_EQ(r.exit, RigNodeExit::kStopRequest);
  EXPECT_GE(r.received, 4u);  // about six answered heartbeats
}

}  // namespace
}  // namespace rigmpc
