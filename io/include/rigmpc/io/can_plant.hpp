#pragma once
// The controller's end of the CAN protocol (docs/design.md, "CAN protocol"), written once for every
// transport (SocketCAN or UDP, transport.hpp):
//   Start():  open the device, NMT start to the rig node, wait for its heartbeat to say operational.
//   Read(k):  SYNC with counter k mod 240 + 1, then wait (reply timeout) for the TPDO1 whose echo
//             matches and that was received after the SYNC went out; heartbeats, EMCY and error
//             frames that arrive meanwhile are served.
//   Write(k): RPDO1 with the command and the same counter.
//   Stop():   a zero, disabled RPDO1 and NMT stop, then close the device.
// The controller's heartbeat goes out every heartbeat period from Read/Write. fault() reports what
// persists, never one frame: a rig heartbeat missing for the heartbeat timeout, the rig's heartbeat
// saying non-operational for io.rig_state_persistence with no operational one between, a bus-off
// not restarted within the bus-off timeout, a device error; and an EMCY from the rig (its COB-ID,
// and over UDP its address: the rig sends one per error, so it is not waited for).
// Everything else (other nodes' heartbeats, stale or early replies) is counted in CanPlantStats.
//
// Real-time safety: Read, Write and fault() (when there is none) allocate nothing and never throw;
// Start may allocate and throws std::runtime_error naming the device.

#include <cstdint>
#include <memory>
#include <string>

#include "rigmpc/io/codec.hpp"
#include "rigmpc/io/transport.hpp"
#include "rigmpc/model/plant.hpp"

namespace rigmpc {

struct CanPlantStats {
  long syncs{};
  long fresh{};
  long missing{};
  long invalid{};
  long stale_replies{};     // TPDO1 with another tick's SYNC echo
  long early_replies{};     // TPDO1 with this tick's echo, received before the SYNC went out
  long non_operational_heartbeats{};  // rig heartbeats that said pre-operational, stopped or boot-up
  long error_frames{};
  long bus_off_events{};
  long restarts{};
  long emcy{};
  long heartbeats_sent{};
  long rig_heartbeats{};
};

class CanProtocolPlant final : public Plant {
 public:
  /// `reply_timeout` [s] bounds each Read's wait for the sensors (IoConfig::reply_timeout for the
  /// realtime clock, lockstep_reply_timeout otherwise).
  CanProtocolPlant(std::unique_ptr<FrameTransport> transport, const IoConfig& io, double ts, double reply_timeout);
  ~CanProtocolPlant() override;

  void Start() override;
  PlantSample Read(long k) noexcept override;
  void Write(long k, const RigCommand& cmd) noexcept override;
  void Stop() noexcept override;
  std::string fault() const override;
  std::string name() const override { return transport_->name(); }

  const CanPlantStats& stats() const noexcept { return stats_; }
  const CodecStats& codec_stats() const noexcept { return codec_.stats(); }
  FrameTransport& transport() noexcept { return *transport_; }
  const FrameTransport& transport() const noexcept { return *transport_; }
  NmtState rig_state() const noexcept { return rig_state_; }
  bool bus_off() const noexcept { return bus_off_; }
  /// CLOCK_MONOTONIC time the last SYNC went out [ns] (with PlantSample::receive_ns: the round trip).
  std::int64_t last_sync_ns() const noexcept { return last_sync_ns_; }

 private:
  void Serve(const DecodedFrame& d, std::int64_t rx_ns) noexcept;
  void Periodic(std::int64_t now_ns) noexcept;
  void SetFault(const char* fmt, ...) noexcept __attribute__((format(printf, 2, 3)));

  std::unique_ptr<FrameTransport> transport_;
  FrameCodec codec_;
  IoConfig io_;
  double ts_;
  std::int64_t reply_timeout_ns_;
  std::int64_t hb_period_ns_;
  std::int64_t hb_timeout_ns_;
  std::int64_t state_persistence_ns_;
  std::int64_t bus_off_timeout_ns_;

  bool started_{false};
  std::uint8_t last_counter_{1};
  std::int64_t next_heartbeat_ns_{};
  std::int64_t last_rig_heartbeat_ns_{};
  std::int64_t last_sync_ns_{};
  NmtState rig_state_{NmtState::kBootUp};
  std::int64_t non_operational_since_ns_{-1};   // the first of an unbroken run of non-operational heartbeats
  bool bus_off_{false};
  std::int64_t bus_off_since_ns_{};
  bool has_fault_{false};
  char fault_[160]{};
  CanPlantStats stats_;
};

}  // namespace rigmpc
