#pragma once
// The `io:` section of config/rig.yaml: the CAN frame map (every COB-ID, offset, type and scale)
// and the protocol's timing. The defaults are the map of docs/design.md ("CAN protocol"):
//   SYNC 0x080 [counter u8 1..240]; TPDO1 0x190 [speed i16 mV, pos1 i16, pos2 i16, status u8, echo u8];
//   RPDO1 0x210 [u1 i16 mV, u2 i16 mV, brake i16 mV, flags u8 (bit0 enable), counter u8];
//   heartbeat 0x700 + node id [NMT state u8]; NMT 0x000 [command u8, node u8]; EMCY 0x090
//   [code u16, register u8, 5 bytes vendor]. Little-endian.

#include <cstdint>
#include <string>

#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

enum class FieldType : std::uint8_t { kUint8, kInt8, kUint16, kInt16, kUint32, kInt32 };
/// "uint8", "int8", "uint16", "int16", "uint32", "int32"; 0 bytes for none.
int FieldBytes(FieldType t) noexcept;
const char* ToString(FieldType t) noexcept;

/// One field of a frame: physical value = raw * scale, accepted only inside [min, max].
struct FieldSpec {
  int offset{};
  FieldType type{FieldType::kUint8};
  double scale{1.0};
  double min{-1e300};
  double max{1e300};
};

struct FrameMap {
  std::uint32_t sync_id{0x080};
  int sync_len{1};
  FieldSpec sync_counter{0, FieldType::kUint8, 1.0, 1, 240};

  std::uint32_t sensors_id{0x190};
  int sensors_len{8};
  FieldSpec speed{0, FieldType::kInt16, 0.001, -12.0, 12.0};       // [V] on the wire in mV
  FieldSpec pos1{2, FieldType::kInt16, 1.0, -32768, 32767};        // raw counts
  FieldSpec pos2{4, FieldType::kInt16, 1.0, -32768, 32767};
  FieldSpec status{6, FieldType::kUint8, 1.0, 0, 255};
  FieldSpec sensors_sync{7, FieldType::kUint8, 1.0, 1, 240};

  std::uint32_t commands_id{0x210};
  int commands_len{8};
  // [V] on the wire in mV; the range is the drive rating (kDriveRating), which no map may exceed.
  FieldSpec u1{0, FieldType::kInt16, 0.001, -2.5, 2.5};
  FieldSpec u2{2, FieldType::kInt16, 0.001, -2.5, 2.5};
  FieldSpec brake{4, FieldType::kInt16, 0.001, -10.0, 10.0};
  FieldSpec flags{6, FieldType::kUint8, 1.0, 0, 255};
  int enable_bit{0};
  FieldSpec commands_sync{7, FieldType::kUint8, 1.0, 1, 240};

  std::uint32_t heartbeat_base{0x700};  // heartbeat COB-ID = base + node id
  std::uint32_t nmt_id{0x000};
  std::uint32_t emcy_id{0x090};
  int emcy_len{8};
};

struct IoConfig {
  std::uint8_t rig_node{0x10};
  std::uint8_t controller_node{0x01};
  FrameMap frames;
  double reply_timeout{0.003};           // realtime clock: wait this long for TPDO1 after SYNC [s]
  double lockstep_reply_timeout{0.02};   // lockstep and fast clocks [s]
  double heartbeat_period{0.1};          // own heartbeat [s]
  double heartbeat_timeout{0.3};         // the peer's heartbeat missing this long is a fault [s]
  // The rig's heartbeat saying non-operational this long, with no operational one between, is a
  // fault [s]; one such heartbeat is counted, not a stop. At most heartbeat_timeout.
  double rig_state_persistence{0.2};
  double start_timeout{1.0};             // NMT start until the rig reports operational [s]
  double bus_off_timeout{0.1};           // bus-off not restarted within this is a fault [s]
  std::string udp_controller{"127.0.0.1:15701"};  // default UDP endpoints (loopback)
  std::string udp_rig{"127.0.0.1:15710"};

  std::uint32_t controller_heartbeat_id() const noexcept { return frames.heartbeat_base + controller_node; }
  std::uint32_t rig_heartbeat_id() const noexcept { return frames.heartbeat_base + rig_node; }
};

/// Reads the `io` section; every key is optional (the default map), unknown keys are errors, and
/// every error names file, line, column and key path. Checks that fields fit their frames, do not
/// overlap, that no two frames share a COB-ID, and that the command ranges keep to the hard limits
/// (u1, u2 within the drive rating, brake within the brake rating; model/hard_limits.hpp).
IoConfig ParseIoConfig(const YamlNode& io);
/// The `io` section of a whole config file (`root`), or the defaults when it has none.
IoConfig IoConfigOf(const YamlNode& root);
/// Throws ConfigError (prefixed with `where`) for an inconsistent map.
void ValidateFrameMap(const FrameMap& map, const std::string& where);

struct LoggerConfig {
  int ring_capacity{16384};       // records (rounded up to a power of two); ~80 s of 5 ms ticks
  double drain_period{0.02};      // the writer thread wakes this often [s]
};
LoggerConfig ParseLoggerConfig(const YamlNode& logger);
/// The `logger` section of a whole config file, or the defaults.
LoggerConfig LoggerConfigOf(const YamlNode& root);

}  // namespace rigmpc
