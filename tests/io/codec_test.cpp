// The frame codec against hand-computed frames (the default map, docs/io.md), configurable maps, and
// the rejection of malformed frames.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>

#include "fake_transport.hpp"
#include "rigmpc/io/can_frame.hpp"
#include "rigmpc/io/codec.hpp"
#include "rigmpc/io/io_config.hpp"

namespace rigmpc {
namespace {

using test::Frame;

void ExpectBytes(const CanFrame& f, std::uint32_t id, std::initializer_list<int> bytes) {
  EXPECT_EQ(f.id, id);
  ASSERT_EQ(f.len, bytes.size());
  std::size_t i = 0;
  for (int b : bytes) {
    EXPECT_EQ(f.data[i], b) << "byte " << i << " of frame 0x" << std::hex << id;
    ++i;
  }
}

TEST(Codec, SyncIsOneCounterByteFrom1To240) {
  FrameCodec c{IoConfig{}};
  ExpectBytes(c.EncodeSync(17), 0x080, {0x11});
  EXPECT_EQ(c.SyncCounter(0), 1);
  EXPECT_EQ(c.SyncCounter(239), 240);
  EXPECT_EQ(c.SyncCounter(240), 1);
  EXPECT_EQ(c.SyncCounter(1000), 1000 % 240 + 1);
  const DecodedFrame d = c.Decode(Frame(0x080, {0xF0}));
  ASSERT_EQ(d.kind, FrameKind::kSync);
  EXPECT_EQ(d.sync, 240);
}

TEST(Codec, SensorsFrameByHand) {
  FrameCodec c{IoConfig{}};
  // speed 2.345 V = 2345 mV = 0x0929; pos1 -2 = 0xFFFE; pos2 1000 = 0x03E8; status 1; echo 17.
  SensorPayload s{2.345, -2, 1000, 0x01, 17};
  ExpectBytes(c.EncodeSensors(s), 0x190, {0x29, 0x09, 0xFE, 0xFF, 0xE8, 0x03, 0x01, 0x11});
  // -6.5 V = -6500 mV = 0xE69C
  const DecodedFrame d = c.Decode(Frame(0x190, {0x9C, 0xE6, 0x00, 0x80, 0xFF, 0x7F, 0x00, 0x05}));
  ASSERT_EQ(d.kind, FrameKind::kSensors);
  EXPECT_EQ(d.sensors.speed, -6.5);
  EXPECT_EQ(d.sensors.pos1, -32768);
  EXPECT_EQ(d.sensors.pos2, 32767);
  EXPECT_EQ(d.sensors.status, 0);
  EXPECT_EQ(d.sensors.sync, 5);
}

TEST(Codec, CommandsFrameByHand) {
  FrameCodec c{IoConfig{}};
  // u1 1.5 V = 1500 = 0x05DC; u2 -0.25 V = -250 = 0xFF06; brake 0.8 V = 800 = 0x0320; enable; 240.
  ExpectBytes(c.EncodeCommands(RigCommand{1.5, -0.25, 0.8, true}, 240), 0x210,
              {0xDC, 0x05, 0x06, 0xFF, 0x20, 0x03, 0x01, 0xF0});
  ExpectBytes(c.EncodeCommands(RigCommand{0, 0, 0, false}, 3), 0x210, {0, 0, 0, 0, 0, 0, 0x00, 0x03});
  const DecodedFrame d = c.Decode(Frame(0x210, {0x3C, 0xF6, 0xC4, 0x09, 0x00, 0x00, 0x01, 0x07}));
  ASSERT_EQ(d.kind, FrameKind::kCommands);
  EXPECT_EQ(d.commands.cmd.u1, -2.5);  // 0xF63C = -2500
  EXPECT_EQ(d.commands.cmd.u2, 2.5);   // 0x09C4 = 2500
  EXPECT_EQ(d.commands.cmd.brake, 0.0);
  EXPECT_TRUE(d.commands.cmd.enable);
  EXPECT_EQ(d.commands.sync, 7);
  EXPECT_EQ(c.clamped(), 0);
}

TEST(Codec, CommandsBeyondTheirRangeAreClampedAndCounted) {
  // The motor commands' range is the drive rating (2.5 V), the brake's the brake rating (10 V).
  FrameCodec c{IoConfig{}};
  const CanFrame f = c.EncodeCommands(RigCommand{40.0, NAN, -11.0, true}, 1);
  const DecodedFrame d = c.Decode(f);
  ASSERT_EQ(d.kind, FrameKind::kCommands);
  EXPECT_EQ(d.commands.cmd.u1, 2.5);
  EXPECT_EQ(d.commands.cmd.u2, 0.0);
  EXPECT_EQ(d.commands.cmd.brake, -10.0);
  EXPECT_EQ(c.clamped(), 1);
}

TEST(Codec, HeartbeatNmtEmcyByHand) {
  FrameCodec c{IoConfig{}};
  ExpectBytes(c.EncodeHeartbeat(0x01, NmtState::kOperational), 0x701, {0x05});
  ExpectBytes(c.EncodeHeartbeat(0x10, NmtState::kPreOperational), 0x710, {0x7F});
  ExpectBytes(c.EncodeNmt(NmtCommand::kStart, 0x10), 0x000, {0x01, 0x10});
  ExpectBytes(c.EncodeNmt(NmtCommand::kStop, 0x10), 0x000, {0x02, 0x10});
  DecodedFrame d = c.Decode(Frame(0x710, {0x04}));
  ASSERT_EQ(d.kind, FrameKind::kHeartbeat);
  EXPECT_EQ(d.node, 0x10);
  EXPECT_EQ(d.state, NmtState::kStopped);
  d = c.Decode(Frame(0x000, {0x80, 0x00}));
  ASSERT_EQ(d.kind, FrameKind::kNmt);
  EXPECT_EQ(d.nmt, NmtCommand::kPreOperational);
  EXPECT_EQ(d.node, 0);
  // EMCY: code 0x3210 (DC link over-voltage), error register 0x81, vendor 01..05.
  d = c.Decode(Frame(0x090, {0x10, 0x32, 0x81, 1, 2, 3, 4, 5}));
  ASSERT_EQ(d.kind, FrameKind::kEmcy);
  EXPECT_EQ(d.emcy.code, 0x3210);
  EXPECT_EQ(d.emcy.error_register, 0x81);
  EXPECT_EQ(d.emcy.vendor[4], 5);
  ExpectBytes(c.EncodeEmcy(d.emcy), 0x090, {0x10, 0x32, 0x81, 1, 2, 3, 4, 5});
}

TEST(Codec, UdpWireLayoutIsStructCanFrame) {
  const CanFrame f = Frame(0x190, {0x29, 0x09, 0xFE, 0xFF, 0xE8, 0x03, 0x01, 0x11});
  std::array<std::uint8_t, 16> wire{};
  PackUdpFrame(f, wire);
  const std::array<std::uint8_t, 16> expected = {0x90, 0x01, 0x00, 0x00, 0x08, 0, 0, 0,
                                                 0x29, 0x09, 0xFE, 0xFF, 0xE8, 0x03, 0x01, 0x11};
  EXPECT_EQ(wire, expected);
  CanFrame back;
  ASSERT_TRUE(UnpackUdpFrame(wire, back));
  EXPECT_EQ(back.id, f.id);
  EXPECT_EQ(back.len, f.len);
  EXPECT_EQ(back.data, f.data);
  EXPECT_FALSE(UnpackUdpFrame(std::span<const std::uint8_t>(wire.data(), 15), back));
  wire[4] = 9;
  EXPECT_FALSE(UnpackUdpFrame(wire, back));
}

TEST(Codec, MalformedFramesAreRejectedAndCounted) {
  FrameCodec c{IoConfig{}};
  struct Case {
    CanFrame f;
    RejectReason why;
  };
  const Case cases[] = {
      {Frame(0x190, {0x29, 0x09, 0xFE, 0xFF, 0xE8, 0x03, 0x01}), RejectReason::kWrongLength},   // 7 bytes
      {Frame(0x210, {0xDC, 0x05}), RejectReason::kWrongLength},
      {Frame(0x080, {}), RejectReason::kWrongLength},
      {Frame(0x710, {0x05, 0x00}), RejectReason::kWrongLength},
      {Frame(0x123, {0x01}), RejectReason::kUnknownId},
      {Frame(0x190 | kCanEffFlag, {0, 0, 0, 0, 0, 0, 0, 1}), RejectReason::kUnknownId},   // extended id
      {Frame(0x190 | kCanRtrFlag, {0, 0, 0, 0, 0, 0, 0, 1}), RejectReason::kUnknownId},   // remote frame
      {Frame(0x190, {0x00, 0x80, 0, 0, 0, 0, 0, 1}), RejectReason::kOutOfRange},  // -32.768 V
      {Frame(0x190, {0xE1, 0x2E, 0, 0, 0, 0, 0, 1}), RejectReason::kOutOfRange},  // 12.001 V
      {Frame(0x190, {0, 0, 0, 0, 0, 0, 0, 0}), RejectReason::kOutOfRange},        // echo 0
      {Frame(0x190, {0, 0, 0, 0, 0, 0, 0, 241}), RejectReason::kOutOfRange},      // echo 241
      {Frame(0x080, {0}), RejectReason::kOutOfRange},                              // SYNC counter 0
      {Frame(0x210, {0x11, 0x27, 0, 0, 0, 0, 1, 1}), RejectReason::kOutOfRange},  // u1 = 10.001 V
      {Frame(0x000, {0x05, 0x10}), RejectReason::kOutOfRange},                    // no such NMT command
      {Frame(0x000, {0x01, 0x80}), RejectReason::kOutOfRange},                    // node 128
      {Frame(0x710, {0x03}), RejectReason::kOutOfRange},                          // no such NMT state
  };
  long n = 0;
  for (const Case& k : cases) {
    const DecodedFrame d = c.Decode(k.f);
    EXPECT_EQ(d.kind, FrameKind::kRejected) << "case " << n;
    EXPECT_EQ(d.reject, k.why) << "case " << n << ": " << ToString(d.reject);
    ++n;
  }
  EXPECT_EQ(c.stats().rejected(), n);
  EXPECT_EQ(c.stats().wrong_length, 4);
  EXPECT_EQ(c.stats().unknown_id, 3);
  EXPECT_EQ(c.stats().out_of_range, 9);
  EXPECT_EQ(c.stats().decoded, 0);
}

TEST(Codec, ErrorFramesAreClassified) {
  FrameCodec c{IoConfig{}};
  const DecodedFrame d = c.Decode(Frame(kCanErrFlag | kCanErrBusOff, {0, 0, 0, 0, 0, 0, 0, 0}));
  ASSERT_EQ(d.kind, FrameKind::kError);
  EXPECT_EQ(d.error_class, kCanErrBusOff);
}

TEST(Codec, ExactMillivoltsSurviveTheRoundTrip) {
  FrameCodec c{IoConfig{}};
  for (int mv = -10000; mv <= 10000; mv += 7) {
    const double v = mv / 1000.0;
    const double u = std::clamp(v, -2.5, 2.5);
    const DecodedFrame d = c.Decode(c.EncodeCommands(RigCommand{u, -u, v, true}, 1));
    ASSERT_EQ(d.kind, FrameKind::kCommands);
    ASSERT_EQ(d.commands.cmd.u1, u) << mv;
    ASSERT_EQ(d.commands.cmd.u2, -u) << mv;
    ASSERT_EQ(d.commands.cmd.brake, v) << mv;
  }
}

const char* kCustomMap = R"(io:
  rig_node: 0x20
  controller_node: 0x02
  frames:
    sync: {id: 0x081}
    sensors:
      id: 0x1A0
      len: 6
      fields:
        speed: {offset: 0, type: int32, scale: 0.0001, range: [-20, 20]}
        pos1: {offset: 4, type: int8}
        pos2: {offset: 5, type: int8}
        status: {offset: 3, type: uint8}
        sync: {offset: 3, type: uint8}
)";

TEST(IoConfigTest, OverlappingFieldsAreAnErrorNamingTheField) {
  try {
    ParseIoConfig(YamlNode::LoadString(kCustomMap, "custom.yaml")["io"]);
    FAIL() << "expected an error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("custom.yaml:5:5: io.frames: frames.sensors.status: overlaps another field"), std::string::npos)
        << e.what();
  }
}

TEST(IoConfigTest, ACustomMapDrivesTheCodec) {
  const std::string text = std::string(kCustomMap) + "        # (fixed below)\n";
  std::string fixed = text;
  fixed.replace(fixed.find("speed: {offset: 0, type: int32"), 30, "speed: {offset: 0, type: int16");
  fixed.replace(fixed.find("status: {offset: 3"), 18, "status: {offset: 2");
  const IoConfig io = ParseIoConfig(YamlNode::LoadString(fixed, "custom.yaml")["io"]);
  EXPECT_EQ(io.rig_node, 0x20);
  EXPECT_EQ(io.rig_heartbeat_id(), 0x720U);
  EXPECT_EQ(io.frames.sync_id, 0x081U);
  EXPECT_EQ(io.frames.sensors_id, 0x1A0U);
  FrameCodec c{io};
  // speed 1.2345 V at 0.1 mV = 12345 = 0x3039; status 0; echo 9; pos1 -1; pos2 2.
  const DecodedFrame d = c.Decode(Frame(0x1A0, {0x39, 0x30, 0x00, 0x09, 0xFF, 0x02}));
  ASSERT_EQ(d.kind, FrameKind::kSensors) << ToString(d.reject);
  EXPECT_DOUBLE_EQ(d.sensors.speed, 1.2345);
  EXPECT_EQ(d.sensors.pos1, -1);
  EXPECT_EQ(d.sensors.pos2, 2);
  EXPECT_EQ(d.sensors.sync, 9);
  ExpectBytes(c.EncodeSensors(d.sensors), 0x1A0, {0x39, 0x30, 0x00, 0x09, 0xFF, 0x02});
  // The default TPDO1 id is now unknown.
  EXPECT_EQ(c.Decode(Frame(0x190, {0, 0, 0, 0, 0, 0, 0, 1})).reject, RejectReason::kUnknownId);
}

TEST(IoConfigTest, ErrorsNameFileLineAndKey) {
  const auto expect_error = [](const std::string& yaml, const std::string& needle) {
    try {
      ParseIoConfig(YamlNode::LoadString(yaml, "rig.yaml")["io"]);
      ADD_FAILURE() << "expected an error for " << yaml;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("io:\n  frames:\n    sync: {id: 0x800}\n", "rig.yaml:3:16: io.frames.sync.id: must be an 11-bit");
  expect_error("io:\n  frames:\n    sensors: {fields: {speed: {type: float}}}\n",
               "io.frames.sensors.fields.speed.type: must be one of");
  expect_error("io:\n  frames:\n    commands: {id: 0x080}\n", "COB-ID");
  expect_error("io:\n  rig_nodes: 3\n", "rig.yaml:2:3: io.rig_nodes: unknown key");
  expect_error("io:\n  frames:\n    sensors: {len: 6}\n", "do not fit");
}

TEST(IoConfigTest, ShippedConfigIsTheDefaultMap) {
  const YamlNode root = YamlNode::LoadFile(std::string(RIGMPC_SOURCE_DIR) + "/config/rig.yaml");
  ASSERT_TRUE(root.Has("io"));
  const IoConfig io = IoConfigOf(root);
  const IoConfig def;
  EXPECT_EQ(io.frames.sync_id, def.frames.sync_id);
  EXPECT_EQ(io.frames.sensors_id, def.frames.sensors_id);
  EXPECT_EQ(io.frames.commands_id, def.frames.commands_id);
  EXPECT_EQ(io.frames.emcy_id, def.frames.emcy_id);
  EXPECT_EQ(io.rig_heartbeat_id(), 0x710U);
  EXPECT_EQ(io.controller_heartbeat_id(), 0x701U);
  EXPECT_EQ(io.frames.speed.scale, 0.001);
  EXPECT_EQ(io.frames.u2.offset, 2);
  const LoggerConfig lc = LoggerConfigOf(root);
  EXPECT_GE(lc.ring_capacity, 1024);
}

}  // namespace
}  // namespace rigmpc
