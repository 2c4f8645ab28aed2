// A CAN bus has no sender: the protocol's own checks against forged and spurious frames, on an
// in-memory transport (docs/io.md, "Threat model"). The UDP link adds the sender check on top
// (udp_peer_test.cpp, attack_test.cpp).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "fake_transport.hpp"
#include "rigmpc/io/can_plant.hpp"
#include "rigmpc/io/rig_node.hpp"
#include "rigmpc/model/emulator_config.hpp"

namespace rigmpc {
namespace {

using test::FakeTransport;
using test::Frame;

// The controller's plant against a fake rig that answers NMT start and each SYNC (with 1.25 V).
struct Controller : ::testing::Test {
  Controller() {
    auto t = std::make_unique<FakeTransport>();
    fake = t.get();
    fake->responder = [this](const CanFrame& f, FakeTransport& tr) {
      if (f.id == 0x000 && f.data[0] == 0x01) tr.Inject(Frame(0x710, {0x05}));
      if (f.id == 0x080) tr.Inject(rig.EncodeSensors(SensorPayload{1.25, 10, -10, 0, f.data[0]}));
    };
    plant = std::make_unique<CanProtocolPlant>(std::move(t), IoConfig{}, 0.005, 0.002);
    plant->Start();
  }
  FakeTransport* fake{};
  FrameCodec rig{IoConfig{}};
  std::unique_ptr<CanProtocolPlant> plant;
};

TEST_F(Controller, SensorFramesPreSentForEveryCounterAreNeverUsed) {
  // Queued before the SYNC goes out, one of them carries the right echo: it cannot be the answer.
  for (int counter = 1; counter <= 240; ++counter)
    fake->Inject(rig.EncodeSensors(SensorPayload{0.0, 0, 0, 0, static_cast<std::uint8_t>(counter)}));
  const PlantSample s = plant->Read(4);
  ASSERT_EQ(s.status, SampleStatus::kFresh);
  EXPECT_EQ(s.m.speed, 1.25);   // the rig's reply, not the forged 0 V
  EXPECT_EQ(plant->stats().early_replies, 1);
  EXPECT_EQ(plant->stats().stale_replies, 239);
}

TEST_F(Controller, AnEarlyReplyAloneIsAMissingSampleNotAReading) {
  fake->responder = nullptr;   // the rig does not answer this tick
  fake->Inject(rig.EncodeSensors(SensorPayload{0.0, 0, 0, 0, 5}));
  EXPECT_EQ(plant->Read(4).status, SampleStatus::kMissing);
  EXPECT_EQ(plant->stats().early_replies, 1);
}

TEST_F(Controller, HeartbeatsOfOtherNodesAndOneStoppedHeartbeatAreNoFault) {
  fake->Inject(Frame(0x711, {0x04}));   // another node stopped
  fake->Inject(Frame(0x710, {0x04}));   // a forged "stopped" from the rig's id ...
  plant->Read(0);
  fake->Inject(Frame(0x710, {0x05}));   // ... and the rig's own heartbeat after it
  plant->Read(1);
  EXPECT_TRUE(plant->fault().empty()) << plant->fault();
  EXPECT_EQ(plant->stats().non_operational_heartbeats, 1);
  EXPECT_EQ(plant->rig_state(), NmtState::kOperational);
}

// The rig node's side.
struct RigNodeSide : ::testing::Test {
  RigNodeSide() : emu(DefaultEmulatorConfig(), 0.005) {
    auto t = std::make_unique<FakeTransport>();
    fake = t.get();
    node = std::make_unique<RigNode>(emu, std::move(t), IoConfig{}, RigNodeOptions{});
    node->Open();
    Deliver(codec.EncodeHeartbeat(0x01, NmtState::kOperational));
    Deliver(codec.EncodeNmt(NmtCommand::kStart, 0x10));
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

TEST_F(RigNodeSide, CommandsBeforeAnySyncAreNeverApplied) {
  Deliver(codec.EncodeCommands(RigCommand{2.5, 2.5, 0.0, true}, 1));
  EXPECT_FALSE(node->held_command().enable);
  EXPECT_EQ(node->stats().commands, 0);
  EXPECT_EQ(node->stats().stale_commands, 1);
}

TEST_F(RigNodeSide, OnlyTheCurrentSyncsCounterIsApplied) {
  Deliver(codec.EncodeSync(5));
  Deliver(codec.EncodeCommands(RigCommand{1.5, 0.5, 0.0, true}, 5));
  for (int counter : {4, 6, 100, 240, 1})   // stale, early, forged
    Deliver(codec.EncodeCommands(RigCommand{-2.5, -2.5, 0.0, true}, static_cast<std::uint8_t>(counter)));
  EXPECT_EQ(node->held_command().u1, 1.5);
  EXPECT_EQ(node->held_command().u2, 0.5);
  EXPECT_EQ(node->stats().commands, 1);
  EXPECT_EQ(node->stats().stale_commands, 5);
  Deliver(codec.EncodeSync(6));
  Deliver(codec.EncodeCommands(RigCommand{1.0, 0.0, 0.0, true}, 6));
  EXPECT_EQ(node->held_command().u1, 1.0);
}

TEST_F(RigNodeSide, StaleCommandsDoNotKeepTheWatchdogFed) {
  // Heartbeats keep coming, but no command answers a SYNC any more (the controller is gone and
  // something replays old commands): the watchdog still trips.
  Deliver(codec.EncodeSync(7));
  Deliver(codec.EncodeCommands(RigCommand{2.0, 0.0, 0.0, true}, 7));
  const std::int64_t until = MonotonicNs() + 400'000'000;
  while (MonotonicNs() < until && !node->watchdog_active()) {
    Deliver(codec.EncodeHeartbeat(0x01, NmtState::kOperational));
    Deliver(codec.EncodeCommands(RigCommand{2.0, 0.0, 0.0, true}, 3));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(node->watchdog_active());
  EXPECT_FALSE(node->held_command().enable);
}

TEST_F(RigNodeSide, CommandsBeyondTheDriveRatingAreRejected) {
  // 10 V on the wire (the old frame range): rejected as out of range, never held.
  Deliver(codec.EncodeSync(1));
  Deliver(Frame(0x210, {0x10, 0x27, 0x10, 0x27, 0, 0, 1, 1}));
  Deliver(Frame(0x210, {0xC5, 0x09, 0, 0, 0, 0, 1, 1}));   // 2.501 V
  EXPECT_FALSE(node->held_command().enable);
  EXPECT_EQ(node->codec_stats().out_of_range, 2);
  Deliver(Frame(0x210, {0xC4, 0x09, 0xC4, 0x09, 0, 0, 1, 1}));   // 2.5 V: the rating itself
  EXPECT_EQ(node->held_command().u1, 2.5);
}

}  // namespace
}  // namespace rigmpc
