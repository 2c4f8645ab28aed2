#pragma once
// Frame transports: the one seam between the CAN protocol (can_plant.hpp, rig_node.hpp) and a
// device. SocketCAN carries the frames on a CAN bus; UDP carries the same frames as 16-byte
// datagrams (can_frame.hpp) for hardware-in-the-loop and tests.
//
// Who may send (docs/io.md, "Threat model"): a UDP transport delivers only datagrams whose source
// is its configured peer (address and port); a CAN bus has no sender, so the protocol above checks
// the SYNC counters instead. Everything dropped here is counted in TransportStats by reason.
//
// Lifecycle: Open() creates and binds the socket and may throw std::runtime_error naming the device;
// Send() and Receive() are real-time safe (no allocation, no exception, no lock); Close() is
// idempotent. A transport is used from one thread.

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "rigmpc/io/can_frame.hpp"

namespace rigmpc {

/// CLOCK_MONOTONIC now [ns].
std::int64_t MonotonicNs() noexcept;

enum class ReceiveStatus : std::uint8_t { kFrame, kTimeout, kError };

struct TransportStats {
  long sent{};
  long send_errors{};     // the device refused a frame (queue full, interface down)
  long received{};
  long malformed{};       // datagrams that are not a 16-byte frame
  long foreign{};         // datagrams from another address or port than the peer's: never delivered
  long error_frames{};    // UDP: error frames, which only a local CAN controller makes: never delivered
  int last_errno{};
};

class FrameTransport {
 public:
  virtual ~FrameTransport() = default;
  /// Opens the device; only frames with these 11-bit ids (and error frames) need to be delivered.
  virtual void Open(std::span<const std::uint32_t> receive_ids) = 0;
  virtual bool Send(const CanFrame& f) noexcept = 0;
  /// Waits until a frame arrives or CLOCK_MONOTONIC reaches deadline_ns. rx_ns is the frame's
  /// receive time (the kernel's timestamp where the device gives one) on CLOCK_MONOTONIC.
  virtual ReceiveStatus Receive(CanFrame& f, std::int64_t deadline_ns, std::int64_t& rx_ns) noexcept = 0;
  virtual void Close() noexcept = 0;
  virtual bool is_open() const noexcept = 0;
  /// "udp:127.0.0.1:15701,127.0.0.1:15710" or "can:can0".
  virtual const std::string& name() const noexcept = 0;
  const TransportStats& stats() const noexcept { return stats_; }

 protected:
  TransportStats stats_;
};

/// An IPv4 host:port. Parse accepts "HOST:PORT", ":PORT" or "PORT" (host 127.0.0.1) and "localhost".
struct UdpEndpoint {
  std::string host{"127.0.0.1"};
  std::uint16_t port{};
  static UdpEndpoint Parse(const std::string& text);   // throws std::invalid_argument
  std::string str() const { return host + ":" + std::to_string(port); }
};

class UdpTransport final : public FrameTransport {
 public:
  /// Binds `local`, sends to `remote` and delivers only what comes from `remote` (address and port).
  /// Port 0 for local binds an ephemeral port (local_port()).
  UdpTransport(UdpEndpoint local, UdpEndpoint remote);
  ~UdpTransport() override { Close(); }
  void Open(std::span<const std::uint32_t> receive_ids) override;
  bool Send(const CanFrame& f) noexcept override;
  ReceiveStatus Receive(CanFrame& f, std::int64_t deadline_ns, std::int64_t& rx_ns) noexcept override;
  void Close() noexcept override;
  bool is_open() const noexcept override { return fd_ >= 0; }
  const std::string& name() const noexcept override { return name_; }
  /// The bound port (after Open).
  std::uint16_t local_port() const noexcept { return local_port_; }
  /// Changes the peer, the destination and the only accepted source (before or after Open); not
  /// real-time safe.
  void set_remote(const UdpEndpoint& remote);

 private:
  bool FromPeer(const sockaddr_in& from, socklen_t len) const noexcept;

  UdpEndpoint local_;
  UdpEndpoint remote_;
  std::string name_;
  int fd_{-1};
  std::uint16_t local_port_{};
  sockaddr_in remote_addr_{};
};

class SocketCanTransport final : public FrameTransport {
 public:
  explicit SocketCanTransport(std::string interface);
  ~SocketCanTransport() override { Close(); }
  /// PF_CAN/CAN_RAW on the interface, kernel filters for receive_ids, all error classes, SO_TIMESTAMP.
  /// Throws naming the interface when it is missing, down or not permitted.
  void Open(std::span<const std::uint32_t> receive_ids) override;
  bool Send(const CanFrame& f) noexcept override;
  ReceiveStatus Receive(CanFrame& f, std::int64_t deadline_ns, std::int64_t& rx_ns) noexcept override;
  void Close() noexcept override;
  bool is_open() const noexcept override { return fd_ >= 0; }
  const std::string& name() const noexcept override { return name_; }
  const std::string& interface() const noexcept { return iface_; }

 private:
  std::string iface_;
  std::string name_;
  int fd_{-1};
};

/// "udp:LOCAL,REMOTE" (either may be empty for its default), "udp" alone, or "can:IFACE".
/// `default_local` and `default_remote` depend on the side (controller or rig node).
std::unique_ptr<FrameTransport> MakeTransport(const std::string& spec, const std::string& default_local,
                                              const std::string& default_remote);

}  // namespace rigmpc
