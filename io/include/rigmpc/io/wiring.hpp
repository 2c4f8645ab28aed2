#pragma once
// Wiring faults of a rig for bring-up tests (`rigmpc emulate --wiring FILE`, which `rigmpc check`
// must catch): a drive connected the wrong way round or not at all, a sensor reversed or silent.
// They sit between the rig node and the bus: WiredTransport decorates the node's transport and
// rewrites the commands that arrive for the drives and the sensor readings that leave, so the
// emulator's physics stay those of a well-wired rig. A file holds one section:
//
//   wiring:                # every key optional; normal unless given
//     motor1: reversed     # normal | reversed | open (not connected: a dead motor)
//     motor2: normal
//     brake: normal        # normal | open
//     tachometer: normal   # normal | reversed | open (reads 0 V)
//     position1: normal    # normal | reversed | open (reads 0 counts)
//     position2: normal
//
// ApplyWiring and WiredTransport's Send and Receive are real-time safe.

#include <cstdint>
#include <memory>
#include <string>

#include "rigmpc/io/codec.hpp"
#include "rigmpc/io/transport.hpp"
#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

enum class Wire : std::uint8_t { kNormal, kReversed, kOpen };
const char* ToString(Wire w) noexcept;

struct Wiring {
  Wire motor1{Wire::kNormal};
  Wire motor2{Wire::kNormal};
  Wire brake{Wire::kNormal};
  Wire tachometer{Wire::kNormal};
  Wire position1{Wire::kNormal};
  Wire position2{Wire::kNormal};

  bool normal() const noexcept;
  /// "motor1 reversed, tachometer open", or "normal".
  std::string Describe() const;
};

/// Reads a `wiring` section; unknown keys and values are errors naming file, line and key.
Wiring ParseWiring(const YamlNode& wiring);
/// A file whose one top-level key is `wiring`.
Wiring LoadWiring(const std::string& path);

/// What the drives receive of a command, and what leaves the rig of a reading.
void ApplyWiring(const Wiring& w, RigCommand& cmd) noexcept;
void ApplyWiring(const Wiring& w, SensorPayload& s) noexcept;

class WiredTransport final : public FrameTransport {
 public:
  WiredTransport(std::unique_ptr<FrameTransport> inner, const Wiring& wiring, const IoConfig& io);
  void Open(std::span<const std::uint32_t> receive_ids) override { inner_->Open(receive_ids); }
  /// Sensor frames go out rewired.
  bool Send(const CanFrame& f) noexcept override;
  /// Command frames come in rewired.
  ReceiveStatus Receive(CanFrame& f, std::int64_t deadline_ns, std::int64_t& rx_ns) noexcept override;
  void Close() noexcept override { inner_->Close(); }
  bool is_open() const noexcept override { return inner_->is_open(); }
  const std::string& name() const noexcept override { return inner_->name(); }

 private:
  std::unique_ptr<FrameTransport> inner_;
  Wiring wiring_;
  FrameCodec codec_;
};

}  // namespace rigmpc
