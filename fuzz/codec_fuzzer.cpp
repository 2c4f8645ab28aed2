// Fuzzes the CAN frame decoder (io/codec.hpp FrameCodec::Decode) with the default frame map, on raw
// frames (any id, any length byte, any data) and on 16-byte UDP datagrams. Properties: never
// crashes; a frame is decoded or rejected with a reason; a decoded sensor or command frame carries
// finite values inside the map's ranges, and re-encoding it decodes to the same values.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "rigmpc/io/codec.hpp"

namespace {

rigmpc::FrameCodec& Codec() {
  static rigmpc::FrameCodec codec{rigmpc::IoConfig{}};
  return codec;
}

void Check(bool ok) {
  if (!ok) std::abort();
}

void CheckFrame(const rigmpc::CanFrame& f) {
  using namespace rigmpc;
  FrameCodec& codec = Codec();
  const FrameMap& map = codec.config().frames;
  const DecodedFrame d = codec.Decode(f);
  Check((d.kind == FrameKind::kRejected) == (d.reject != RejectReason::kNone));
  if (d.kind == FrameKind::kSensors) {
    const SensorPayload& s = d.sensors;
    Check(std::isfinite(s.speed) && s.speed >= map.speed.min && s.speed <= map.speed.max);
    Check(s.sync >= 1 && s.sync <= 240);
    const DecodedFrame again = codec.Decode(codec.EncodeSensors(s));
    Check(again.kind == FrameKind::kSensors && again.sensors.speed == s.speed && again.sensors.pos1 == s.pos1 &&
          again.sensors.pos2 == s.pos2 && again.sensors.status == s.status && again.sensors.sync == s.sync);
  } else if (d.kind == FrameKind::kCommands) {
    const RigCommand& c = d.commands.cmd;
    Check(std::isfinite(c.u1) && std::isfinite(c.u2) && std::isfinite(c.brake));
    Check(c.u1 >= map.u1.min && c.u1 <= map.u1.max && c.u2 >= map.u2.min && c.u2 <= map.u2.max);
    const DecodedFrame again = codec.Decode(codec.EncodeCommands(c, d.commands.sync));
    Check(again.kind == FrameKind::kCommands && again.commands.cmd.u1 == c.u1 && again.commands.cmd.u2 == c.u2 &&
          again.commands.cmd.brake == c.brake && again.commands.cmd.enable == c.enable &&
          again.commands.sync == d.commands.sync);
  } else if (d.kind == FrameKind::kSync) {
    Check(d.sync >= 1 && d.sync <= 240);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rigmpc;
  // Raw frames, 13 bytes each: id (4, little-endian, flag bits included), len (1, unchecked), data (8).
  for (std::size_t at = 0; at + 13 <= size; at += 13) {
    CanFrame f;
    std::uint32_t id = 0;
    std::memcpy(&id, data + at, 4);
    f.id = id;
    f.len = data[at + 4];
    std::memcpy(f.data.data(), data + at + 5, 8);
    CheckFrame(f);
  }
  // The whole input as one UDP datagram (rejected unless it is 16 bytes with len <= 8).
  CanFrame f;
  if (UnpackUdpFrame(std::span<const std::uint8_t>(data, size), f)) {
    Check(f.len <= 8);
    CheckFrame(f);
  }
  return 0;
}
