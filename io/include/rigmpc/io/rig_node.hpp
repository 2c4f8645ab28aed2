#pragma once
// The rig's end of the CAN protocol, with the emulator as the rig (`rigmpc emulate`):
//   - NMT: boots pre-operational; start -> operational (the emulator is reset to rest at t = 0 with
//     its seed, so that every run starts the same), stop -> stopped, pre-op -> pre-operational,
//     reset node -> reset and pre-operational. PDOs are served in the operational state only.
//   - SYNC: answered with TPDO1 (speed, positions, status, SYNC echo). Lockstep clock: each SYNC after
//     the first advances the emulator one Ts with the command held since the previous SYNC (ZOH), so
//     that the k-th SYNC samples time k Ts. Realtime clock: the emulator advances every Ts on its own.
//   - RPDO1: the command to hold, only if its counter is the last SYNC's (since NMT start); any
//     other is counted (stale_commands) and never applied, and does not feed the watchdog.
//   - Heartbeat every heartbeat period, and at once on every NMT state change.
//   - Watchdog: the controller's heartbeat or its commands missing for the emulator's heartbeat_timeout
//     (300 ms) zero and disable the held command and set kRigStatusWatchdog in the status byte, until
//     both come back.
// One thread runs the node (Run or Poll); the observers marked "any thread" may be read from others.

#include <atomic>
#include <cstdint>
#include <memory>

#include "rigmpc/io/codec.hpp"
#include "rigmpc/io/transport.hpp"
#include "rigmpc/model/emulator.hpp"

namespace rigmpc {

struct RigNodeOptions {
  bool lockstep{true};
  double idle_exit{0.0};        // exit Run() after this long without a controller's frame [s]; 0 = never
  bool reset_on_start{true};    // NMT start resets the emulator to rest at t = 0
};

struct RigNodeStats {
  long syncs{};
  long commands{};              // RPDO1 applied
  long stale_commands{};        // RPDO1 whose counter is not the last SYNC's: never applied
  long ignored{};               // PDOs outside the operational state
  long watchdog_trips{};
  long nmt_commands{};
};

enum class RigNodeExit : std::uint8_t { kStopRequest, kIdle, kTransportError };
const char* ToString(RigNodeExit e) noexcept;

class RigNode {
 public:
  RigNode(RigEmulator& emulator, std::unique_ptr<FrameTransport> transport, const IoConfig& io,
          const RigNodeOptions& options);

  /// Opens the device (throws naming it) and sends the boot-up heartbeat.
  void Open();
  /// Serves frames until `stop` becomes true, the idle timeout or a device error.
  RigNodeExit Run(const std::atomic<bool>& stop);
  /// Serves at most one frame, waiting until deadline_ns at most, then the periodic work. False on a
  /// device error.
  bool Poll(std::int64_t deadline_ns) noexcept;
  void Close() noexcept { transport_->Close(); }
  /// Sends an EMCY frame (tests and fault injection).
  void SendEmcy(const EmcyPayload& e) noexcept { transport_->Send(codec_.EncodeEmcy(e)); }

  // Any thread:
  NmtState state() const noexcept { return state_.load(std::memory_order_acquire); }
  bool watchdog_active() const noexcept { return watchdog_.load(std::memory_order_acquire); }
  std::int64_t last_controller_ns() const noexcept { return last_contact_ns_.load(std::memory_order_acquire); }
  std::int64_t watchdog_trip_ns() const noexcept { return trip_ns_.load(std::memory_order_acquire); }
  long syncs_answered() const noexcept { return syncs_.load(std::memory_order_acquire); }

  // Node thread:
  const RigNodeStats& stats() const noexcept { return stats_; }
  const CodecStats& codec_stats() const noexcept { return codec_.stats(); }
  const RigCommand& held_command() const noexcept { return held_; }
  FrameTransport& transport() noexcept { return *transport_; }

 private:
  void Serve(const DecodedFrame& d, std::int64_t now) noexcept;
  bool FromController(const DecodedFrame& d) const noexcept;
  void Periodic(std::int64_t now) noexcept;
  void SetState(NmtState s) noexcept;
  std::int64_t NextWake(std::int64_t now) const noexcept;

  RigEmulator& emu_;
  std::unique_ptr<FrameTransport> transport_;
  FrameCodec codec_;
  IoConfig io_;
  RigNodeOptions opt_;
  std::int64_t ts_ns_;
  std::int64_t hb_period_ns_;
  std::int64_t watchdog_ns_;

  RigCommand held_{0.0, 0.0, 0.0, false};
  bool have_sync_{false};
  std::uint8_t last_sync_{};
  std::int64_t next_heartbeat_ns_{};
  std::int64_t next_step_ns_{};
  std::int64_t last_hb_ns_{};
  std::int64_t last_cmd_ns_{};
  std::int64_t last_frame_ns_{};
  RigNodeStats stats_;
  std::atomic<NmtState> state_{NmtState::kBootUp};
  std::atomic<bool> watchdog_{false};
  std::atomic<std::int64_t> last_contact_ns_{0};
  std::atomic<std::int64_t> trip_ns_{0};
  std::atomic<long> syncs_{0};
};

}  // namespace rigmpc
