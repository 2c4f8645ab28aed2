#pragma once
// The plant interface: what the tick loop reads from and writes to. The backends (the in-process
// emulator, SocketCAN, UDP) live in io/; the interface lives here so that control/'s loop can use
// it without depending on io/ (the one-way dependencies of docs/design.md, "Layout").
//
// Lifecycle (after ros2_control's hardware components): Start() may allocate, open sockets and
// throw; Read() and Write() are real-time safe (no allocation, no exception, no lock); Stop() is the
// safe stop and is safe to call more than once.

#include <cstdint>
#include <string>

#include "rigmpc/model/rig_signals.hpp"

namespace rigmpc {

enum class SampleStatus : std::uint8_t {
  kFresh,    // a new measurement for this tick
  kMissing,  // nothing arrived in time
  kInvalid,  // arrived but unusable (NaN, out of range, bad frame)
};

struct PlantSample {
  RigMeasurement m;          // m.t is the scenario time of the sample (k * Ts)
  SampleStatus status{SampleStatus::kMissing};
  std::uint8_t rig_status{}; // the rig's status byte (0 = ok)
  std::int64_t receive_ns{}; // CLOCK_MONOTONIC receive time, 0 if unknown
};

class Plant {
 public:
  virtual ~Plant() = default;
  /// Connects and enables the rig; may throw std::runtime_error naming the device.
  virtual void Start() = 0;
  /// The measurement of tick k (blocks at most until the tick's deadline on real devices).
  virtual PlantSample Read(long k) noexcept = 0;
  /// The command held until the next tick.
  virtual void Write(long k, const RigCommand& cmd) noexcept = 0;
  /// Zero, disabled commands; NMT stop on CAN. Idempotent.
  virtual void Stop() noexcept = 0;
  /// A fault the device reported (EMCY, bus-off, lost peer); empty when none.
  virtual std::string fault() const { return {}; }
  virtual std::string name() const = 0;
};

}  // namespace rigmpc
