#pragma once
// The bring-up bench of `rigmpc check`: the controller's end of the CAN protocol (UDP or SocketCAN)
// driven tick by tick with the supervisor armed. Every sample goes through its checks (overspeed at
// the check's own limit, lost samples, rig faults, stop requests), every command through its
// limits, and any stop ends in its safe stop: the commands ramp to zero, the drives are disabled,
// NMT stop. On the realtime clock ticks are paced every Ts; on the lockstep clock only while paced
// (the heartbeat test needs wall-clock time to pass).

#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/control/supervisor.hpp"
#include "rigmpc/io/can_plant.hpp"
#include "rigmpc/io/codec.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::app {

struct CheckSample {
  double t{};                 // k Ts [s]
  bool fresh{};
  double y{NAN};              // tachometer [V]; NaN without a fresh sample
  long pos1{};                // position counters, unwrapped [counts]
  long pos2{};
  std::uint8_t status{};      // the rig's status byte
  double rtt_us{NAN};         // SYNC -> sensor frame
};

/// What the rig node's heartbeats said before the controller started it.
struct HeartbeatWatch {
  int heard{};
  NmtState state{NmtState::kBootUp};   // the last state heard
  double period_s{NAN};                // median interval
  std::string emcy;                    // an EMCY heard, if any
};
/// Listens on `spec` for `seconds` (before NMT start; opens and closes its own socket).
HeartbeatWatch WatchHeartbeat(const std::string& spec, const IoConfig& io, double seconds);

class HeartbeatGate;

class CheckBench {
 public:
  /// `supervisor` is the rig config's with the check's speed limit as overspeed.
  CheckBench(const std::string& spec, const RigConfigFile& rig, const SupervisorConfig& supervisor, ClockMode clock,
             const std::atomic<bool>* stop_request);
  ~CheckBench();

  /// NMT start and the wait for operational; throws std::runtime_error naming the device.
  void Start();
  /// Holds `cmd` for `seconds`; false once the supervisor stops.
  bool Hold(const RigCommand& cmd, double seconds);
  /// Zero commands until the shaft is still (tachometer below rest_speed and both counters within a
  /// few counts for 0.3 s), at most `timeout` [s]; false when it is not still by then (or on a stop).
  bool Rest(double rest_speed, double timeout);
  /// Drops the controller's heartbeat frames (SYNC and commands go on) while muted.
  void MuteHeartbeat(bool muted);
  /// Wall-clock pacing on the lockstep clock too.
  void SetPaced(bool paced);
  /// The safe stop (ramp, disable, NMT stop); idempotent.
  void SafeStop();

  bool stopping() const noexcept { return supervisor_.stopping(); }
  /// What stopped the supervisor ("overspeed: t = 1.230 s: |speed| ..."), empty when it did not.
  std::string stop_message() const;
  const std::vector<CheckSample>& trace() const noexcept { return trace_; }
  CanProtocolPlant& plant() noexcept { return *plant_; }
  double ts() const noexcept { return ts_; }

 private:
  bool Tick(const RigCommand& cmd);
  void Pace();

  double ts_;
  ClockMode clock_;
  const std::atomic<bool>* stop_request_;
  HeartbeatGate* gate_{};                 // owned by plant_'s transport
  std::unique_ptr<CanProtocolPlant> plant_;
  Supervisor supervisor_;
  std::vector<CheckSample> trace_;
  RigCommand last_{0.0, 0.0, 0.0, false};
  long k_{};
  bool paced_{false};
  std::int64_t next_ns_{};
  bool have_raw_{false};
  std::int16_t raw1_{}, raw2_{};
  long pos1_{}, pos2_{};
  bool started_{false};
  bool stopped_{false};
};

}  // namespace rigmpc::app
