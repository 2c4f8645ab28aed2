#pragma once
// The frame codec: one implementation for every transport and both ends of the link, driven by the
// frame map of config/rig.yaml (io_config.hpp). Decode() classifies a frame by its COB-ID, checks its
// length and the range of every field, and either fills the matching payload or rejects the frame and
// counts why; a rejected frame is never applied. Everything here is real-time safe (no allocation,
// no exception).

#include <array>
#include <cstdint>

#include "rigmpc/io/can_frame.hpp"
#include "rigmpc/io/io_config.hpp"
#include "rigmpc/model/emulator.hpp"

namespace rigmpc {

/// CANopen NMT states as heartbeats carry them (CiA 301).
enum class NmtState : std::uint8_t { kBootUp = 0x00, kStopped = 0x04, kOperational = 0x05, kPreOperational = 0x7F };
enum class NmtCommand : std::uint8_t {
  kStart = 0x01, kStop = 0x02, kPreOperational = 0x80, kResetNode = 0x81, kResetCommunication = 0x82
};
const char* ToString(NmtState s) noexcept;

/// Bits of the rig's status byte (TPDO1) as the emulator node sets them; 0 = all well.
inline constexpr std::uint8_t kRigStatusWatchdog = 0x01;  // motors zeroed: controller heartbeat/commands lost
inline constexpr std::uint8_t kRigStatusDisabled = 0x02;  // the held command is disabled

enum class FrameKind : std::uint8_t {
  kRejected, kSync, kSensors, kCommands, kHeartbeat, kNmt, kEmcy, kError
};
enum class RejectReason : std::uint8_t { kNone, kUnknownId, kWrongLength, kOutOfRange };
const char* ToString(RejectReason r) noexcept;

struct SensorPayload {
  double speed{};           // [V]
  std::int16_t pos1{};
  std::int16_t pos2{};
  std::uint8_t status{};
  std::uint8_t sync{};      // echo of the SYNC counter it answers
};

struct CommandPayload {
  RigCommand cmd{0.0, 0.0, 0.0, false};
  std::uint8_t sync{};
};

struct EmcyPayload {
  std::uint16_t code{};
  std::uint8_t error_register{};
  std::array<std::uint8_t, 5> vendor{};
};

/// What a frame turned out to be. Only the member of `kind` is meaningful.
struct DecodedFrame {
  FrameKind kind{FrameKind::kRejected};
  RejectReason reject{RejectReason::kNone};
  FrameKind rejected_kind{FrameKind::kRejected};  // for kRejected: what the id said it was
  std::uint8_t sync{};             // kSync
  SensorPayload sensors;           // kSensors
  CommandPayload commands;         // kCommands
  std::uint8_t node{};             // kHeartbeat: the sender; kNmt: the addressed node (0 = all)
  NmtState state{};                // kHeartbeat
  NmtCommand nmt{};                // kNmt
  EmcyPayload emcy;                // kEmcy
  std::uint32_t error_class{};     // kError: the error-frame class bits
  std::array<std::uint8_t, 8> error_data{};
};

struct CodecStats {
  long decoded{};
  long unknown_id{};
  long wrong_length{};
  long out_of_range{};
  long rejected() const noexcept { return unknown_id + wrong_length + out_of_range; }
};

class FrameCodec {
 public:
  /// Validates the map (throws ConfigError naming the field) and remembers the ids of both nodes.
  explicit FrameCodec(const IoConfig& config);

  CanFrame EncodeSync(std::uint8_t counter) const noexcept;
  CanFrame EncodeSensors(const SensorPayload& s) const noexcept;
  /// Values beyond a field's range or its type are clamped to them (and counted in clamped()).
  CanFrame EncodeCommands(const RigCommand& cmd, std::uint8_t sync) noexcept;
  CanFrame EncodeHeartbeat(std::uint8_t node, NmtState state) const noexcept;
  CanFrame EncodeNmt(NmtCommand command, std::uint8_t node) const noexcept;
  CanFrame EncodeEmcy(const EmcyPayload& e) const noexcept;

  /// Classifies and decodes; counts every rejection in stats().
  DecodedFrame Decode(const CanFrame& f) noexcept;

  /// The SYNC counter of tick k: 1..240, cycling (CiA 301 counter overflow value 240).
  std::uint8_t SyncCounter(long k) const noexcept;

  const CodecStats& stats() const noexcept { return stats_; }
  long clamped() const noexcept { return clamped_; }
  const IoConfig& config() const noexcept { return cfg_; }

 private:
  IoConfig cfg_;
  CodecStats stats_;
  long clamped_{};
};

// Field access, exposed for tests: the raw integer at f.offset (little-endian) and its physical value.
bool ReadField(const CanFrame& frame, const FieldSpec& f, double& value) noexcept;
/// Writes round(value / scale), clamped to the type; returns false if it had to clamp.
bool WriteField(CanFrame& frame, const FieldSpec& f, double value) noexcept;

}  // namespace rigmpc
