#include "rigmpc/io/codec.hpp"

#include <cmath>
#include <algorithm>

namespace rigmpc {
namespace {

struct TypeRange {
  double lo;
  double hi;
};

constexpr TypeRange RangeOf(FieldType t) noexcept {
  switch (t) {
    case FieldType::kUint8: return {0, 255};
    case FieldType::kInt8: return {-128, 127};
    case FieldType::kUint16: return {0, 65535};
    case FieldType::kInt16: return {-32768, 32767};
    case FieldType::kUint32: return {0, 4294967295.0};
    case FieldType::kInt32: return {-2147483648.0, 2147483647.0};
  }
  return {0, 0};
}

std::uint32_t ReadLe(const CanFrame& f, int offset, int bytes) noexcept {
  std::uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | f.data[static_cast<std::size_t>(offset + i)];
  return v;
}

void WriteLe(CanFrame& f, int offset, int bytes, std::uint32_t v) noexcept {
  for (int i = 0; i < bytes; ++i) {
    f.data[static_cast<std::size_t>(offset + i)] = static_cast<std::uint8_t>(v & 0xFFU);
    v >>= 8;
  }
}

// A scale such as 0.001 is applied as a division by 1000, which is exact for every value that is a
// whole number of mV and representable; the product raw * 0.001 would not be.
double ToPhysical(double raw, double scale) noexcept {
  const double inv = 1.0 / scale;
  const double inv_round = std::round(inv);
  if (std::abs(scale) < 1.0 && inv_round != 0.0 && std::abs(inv - inv_round) < 1e-9 * std::abs(inv))
    return raw / inv_round;
  return raw * scale;
}

double ToRaw(double value, double scale) noexcept {
  const double inv = 1.0 / scale;
  const double inv_round = std::round(inv);
  if (std::abs(scale) < 1.0 && inv_round != 0.0 && std::abs(inv - inv_round) < 1e-9 * std::abs(inv))
    return std::round(value * inv_round);
  return std::round(value / scale);
}

bool InRange(double v, const FieldSpec& f) noexcept { return v >= f.min && v <= f.max; }

}  // namespace

bool ReadField(const CanFrame& frame, const FieldSpec& f, double& value) noexcept {
  const int bytes = FieldBytes(f.type);
  if (bytes == 0 || f.offset < 0 || f.offset + bytes > frame.len) return false;
  const std::uint32_t u = ReadLe(frame, f.offset, bytes);
  double raw = 0;
  switch (f.type) {
    case FieldType::kUint8:
    case FieldType::kUint16:
    case FieldType::kUint32: raw = static_cast<double>(u); break;
    case FieldType::kInt8: raw = static_cast<std::int8_t>(static_cast<std::uint8_t>(u)); break;
    case FieldType::kInt16: raw = static_cast<std::int16_t>(static_cast<std::uint16_t>(u)); break;
    case FieldType::kInt32: raw = static_cast<std::int32_t>(u); break;
  }
  value = ToPhysical(raw, f.scale);
  return true;
}

bool WriteField(CanFrame& frame, const FieldSpec& f, double value) noexcept {
  const int bytes = FieldBytes(f.type);
  if (bytes == 0 || f.offset < 0 || f.offset + bytes > 8) return false;
  bool ok = true;
  if (!std::isfinite(value)) {
    value = 0.0;
    ok = false;
  }
  if (value < f.min) { value = f.min; ok = false; }
  if (value > f.max) { value = f.max; ok = false; }
  double raw = ToRaw(value, f.scale);
  const TypeRange r = RangeOf(f.type);
  if (raw < r.lo) { raw = r.lo; ok = false; }
  if (raw > r.hi) { raw = r.hi; ok = false; }
  const auto as_int = static_cast<std::int64_t>(raw);
  WriteLe(frame, f.offset, bytes, static_cast<std::uint32_t>(as_int & 0xFFFFFFFF));
  return ok;
}

const char* ToString(NmtState s) noexcept {
  switch (s) {
    case NmtState::kBootUp: return "boot-up";
    case NmtState::kStopped: return "stopped";
    case NmtState::kOperational: return "operational";
    case NmtState::kPreOperational: return "pre-operational";
  }
  return "unknown";
}

const char* ToString(RejectReason r) noexcept {
  switch (r) {
    case RejectReason::kNone: return "none";
    case RejectReason::kUnknownId: return "unknown id";
    case RejectReason::kWrongLength: return "wrong length";
    case RejectReason::kOutOfRange: return "out of range";
  }
  return "?";
}

FrameCodec::FrameCodec(const IoConfig& config) : cfg_(config) { ValidateFrameMap(cfg_.frames, "io.frames"); }

std::uint8_t FrameCodec::SyncCounter(long k) const noexcept {
  const auto lo = static_cast<long>(std::max(1.0, cfg_.frames.sync_counter.min));
  const auto hi = static_cast<long>(std::min(240.0, cfg_.frames.sync_counter.max));
  const long span = std::max(hi - lo + 1, 1L);
  return static_cast<std::uint8_t>(lo + ((k % span) + span) % span);
}

CanFrame FrameCodec::EncodeSync(std::uint8_t counter) const noexcept {
  CanFrame f;
  f.id = cfg_.frames.sync_id;
  f.len = static_cast<std::uint8_t>(cfg_.frames.sync_len);
  WriteField(f, cfg_.frames.sync_counter, counter);
  return f;
}

CanFrame FrameCodec::EncodeSensors(const SensorPayload& s) const noexcept {
  const FrameMap& m = cfg_.frames;
  CanFrame f;
  f.id = m.sensors_id;
  f.len = static_cast<std::uint8_t>(m.sensors_len);
  WriteField(f, m.speed, s.speed);
  WriteField(f, m.pos1, s.pos1);
  WriteField(f, m.pos2, s.pos2);
  WriteField(f, m.status, s.status);
  WriteField(f, m.sensors_sync, s.sync);
  return f;
}

CanFrame FrameCodec::EncodeCommands(const RigCommand& cmd, std::uint8_t sync) noexcept {
  const FrameMap& m = cfg_.frames;
  CanFrame f;
  f.id = m.commands_id;
  f.len = static_cast<std::uint8_t>(m.commands_len);
  bool ok = WriteField(f, m.u1, cmd.u1);
  ok = WriteField(f, m.u2, cmd.u2) && ok;
  ok = WriteField(f, m.brake, cmd.brake) && ok;
  const double flags = cmd.enable ? std::ldexp(1.0, m.enable_bit) : 0.0;
  WriteField(f, m.flags, flags);
  WriteField(f, m.commands_sync, sync);
  if (!ok) ++clamped_;
  return f;
}

CanFrame FrameCodec::EncodeHeartbeat(std::uint8_t node, NmtState state) const noexcept {
  CanFrame f;
  f.id = cfg_.frames.heartbeat_base + node;
  f.len = 1;
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

CanFrame FrameCodec::EncodeNmt(NmtCommand command, std::uint8_t node) const noexcept {
  CanFrame f;
  f.id = cfg_.frames.nmt_id;
  f.len = 2;
  f.data[0] = static_cast<std::uint8_t>(command);
  f.data[1] = node;
  return f;
}

CanFrame FrameCodec::EncodeEmcy(const EmcyPayload& e) const noexcept {
  CanFrame f;
  f.id = cfg_.frames.emcy_id;
  f.len = static_cast<std::uint8_t>(cfg_.frames.emcy_len);
  f.data[0] = static_cast<std::uint8_t>(e.code & 0xFFU);
  f.data[1] = static_cast<std::uint8_t>(e.code >> 8);
  f.data[2] = e.error_register;
  for (std::size_t i = 0; i < 5; ++i) f.data[3 + i] = e.vendor[i];
  return f;
}

DecodedFrame FrameCodec::Decode(const CanFrame& f) noexcept {
  const FrameMap& m = cfg_.frames;
  DecodedFrame d;
  const auto reject = [&](FrameKind kind, RejectReason why) {
    d.kind = FrameKind::kRejected;
    d.rejected_kind = kind;
    d.reject = why;
    switch (why) {
      case RejectReason::kUnknownId: ++stats_.unknown_id; break;
      case RejectReason::kWrongLength: ++stats_.wrong_length; break;
      case RejectReason::kOutOfRange: ++stats_.out_of_range; break;
      case RejectReason::kNone: break;
    }
    return d;
  };

  if (f.id & kCanErrFlag) {
    d.kind = FrameKind::kError;
    d.error_class = f.id & kCanEffMask;
    d.error_data = f.data;
    ++stats_.decoded;
    return d;
  }
  // The protocol uses 11-bit data frames only.
  if (f.id & (kCanEffFlag | kCanRtrFlag)) return reject(FrameKind::kRejected, RejectReason::kUnknownId);
  if (f.len > 8) return reject(FrameKind::kRejected, RejectReason::kWrongLength);
  const std::uint32_t id = f.id & kCanSffMask;

  double v = 0;
  if (id == m.sync_id) {
    if (f.len != m.sync_len) return reject(FrameKind::kSync, RejectReason::kWrongLength);
    ReadField(f, m.sync_counter, v);
    if (!InRange(v, m.sync_counter)) return reject(FrameKind::kSync, RejectReason::kOutOfRange);
    d.kind = FrameKind::kSync;
    d.sync = static_cast<std::uint8_t>(v);
  } else if (id == m.sensors_id) {
    if (f.len != m.sensors_len) return reject(FrameKind::kSensors, RejectReason::kWrongLength);
    double speed = 0, p1 = 0, p2 = 0, st = 0, sy = 0;
    ReadField(f, m.speed, speed);
    ReadField(f, m.pos1, p1);
    ReadField(f, m.pos2, p2);
    ReadField(f, m.status, st);
    ReadField(f, m.sensors_sync, sy);
    if (!InRange(speed, m.speed) || !InRange(p1, m.pos1) || !InRange(p2, m.pos2) || !InRange(st, m.status) ||
        !InRange(sy, m.sensors_sync))
      return reject(FrameKind::kSensors, RejectReason::kOutOfRange);
    d.kind = FrameKind::kSensors;
    d.sensors.speed = speed;
    // Positions are wrapping 16-bit counts, whatever the wire type.
    d.sensors.pos1 = static_cast<std::int16_t>(static_cast<std::uint16_t>(static_cast<std::int64_t>(std::round(p1)) & 0xFFFF));
    d.sensors.pos2 = static_cast<std::int16_t>(static_cast<std::uint16_t>(static_cast<std::int64_t>(std::round(p2)) & 0xFFFF));
    d.sensors.status = static_cast<std::uint8_t>(st);
    d.sensors.sync = static_cast<std::uint8_t>(sy);
  } else if (id == m.commands_id) {
    if (f.len != m.commands_len) return reject(FrameKind::kCommands, RejectReason::kWrongLength);
    double u1 = 0, u2 = 0, b = 0, fl = 0, sy = 0;
    ReadField(f, m.u1, u1);
    ReadField(f, m.u2, u2);
    ReadField(f, m.brake, b);
    ReadField(f, m.flags, fl);
    ReadField(f, m.commands_sync, sy);
    if (!InRange(u1, m.u1) || !InRange(u2, m.u2) || !InRange(b, m.brake) || !InRange(fl, m.flags) ||
        !InRange(sy, m.commands_sync))
      return reject(FrameKind::kCommands, RejectReason::kOutOfRange);
    d.kind = FrameKind::kCommands;
    const auto flags = static_cast<std::uint32_t>(fl);
    d.commands.cmd = RigCommand{u1, u2, b, ((flags >> m.enable_bit) & 1U) != 0};
    d.commands.sync = static_cast<std::uint8_t>(sy);
  } else if (id == m.nmt_id) {
    if (f.len != 2) return reject(FrameKind::kNmt, RejectReason::kWrongLength);
    const std::uint8_t c = f.data[0];
    if (c != 0x01 && c != 0x02 && c != 0x80 && c != 0x81 && c != 0x82)
      return reject(FrameKind::kNmt, RejectReason::kOutOfRange);
    if (f.data[1] > 127) return reject(FrameKind::kNmt, RejectReason::kOutOfRange);
    d.kind = FrameKind::kNmt;
    d.nmt = static_cast<NmtCommand>(c);
    d.node = f.data[1];
  } else if (id == m.emcy_id) {
    if (f.len != m.emcy_len) return reject(FrameKind::kEmcy, RejectReason::kWrongLength);
    d.kind = FrameKind::kEmcy;
    d.emcy.code = static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
    d.emcy.error_register = f.data[2];
    for (std::size_t i = 0; i < 5; ++i) d.emcy.vendor[i] = f.data[3 + i];
  } else if (id > m.heartbeat_base && id <= m.heartbeat_base + 127) {
    if (f.len != 1) return reject(FrameKind::kHeartbeat, RejectReason::kWrongLength);
    const std::uint8_t s = f.data[0];
    if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) return reject(FrameKind::kHeartbeat, RejectReason::kOutOfRange);
    d.kind = FrameKind::kHeartbeat;
    d.node = static_cast<std::uint8_t>(id - m.heartbeat_base);
    d.state = static_cast<NmtState>(s);
  } else {
    return reject(FrameKind::kRejected, RejectReason::kUnknownId);
  }
  ++stats_.decoded;
  return d;
}

}  // namespace rigmpc
