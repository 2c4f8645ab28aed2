#include "rigmpc/io/transport.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace rigmpc {
namespace {

static_assert(sizeof(can_frame) == kUdpFrameBytes, "struct can_frame is the UDP wire layout");
static_assert(kCanErrFlag == CAN_ERR_FLAG && kCanEffFlag == CAN_EFF_FLAG && kCanRtrFlag == CAN_RTR_FLAG);
static_assert(kCanErrBusOff == CAN_ERR_BUSOFF && kCanErrRestarted == CAN_ERR_RESTARTED &&
              kCanErrCrtl == CAN_ERR_CRTL && kCanErrBusError == CAN_ERR_BUSERROR);

std::int64_t RealtimeNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// CLOCK_MONOTONIC minus CLOCK_REALTIME. The realtime read is bracketed by two monotonic reads so
// that a preemption between them cannot shift the offset: the narrowest of three brackets wins.
std::int64_t MonotonicMinusRealtimeNs() noexcept {
  std::int64_t best_width = std::numeric_limits<std::int64_t>::max();
  std::int64_t offset = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const std::int64_t before = MonotonicNs();
    const std::int64_t real = RealtimeNs();
    const std::int64_t after = MonotonicNs();
    if (after - before < best_width) {
      best_width = after - before;
      offset = before + (after - before) / 2 - real;
    }
    if (best_width < 2'000) break;
  }
  return offset;
}

// The kernel stamps packets on CLOCK_REALTIME; the loop works on CLOCK_MONOTONIC. A stamp that
// came out late is no trouble, one that came out early would make a reply look older than the
// SYNC it answers: hence the bracketed offset and nanosecond stamps.
std::int64_t ReceiveTimeNs(msghdr& msg) noexcept {
  const std::int64_t mono = MonotonicNs();
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
      const std::int64_t real_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
      const std::int64_t rx = real_ns + MonotonicMinusRealtimeNs();
      return rx <= mono ? rx : mono;
    }
  }
  return mono;
}

// Waits for fd to become readable until deadline; false on timeout.
bool WaitReadable(int fd, std::int64_t deadline_ns) noexcept {
  for (;;) {
    const std::int64_t left = deadline_ns - MonotonicNs();
    if (left <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    timespec ts{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
    const int r = ppoll(&p, 1, &ts, nullptr);
    if (r > 0) return true;
    if (r == 0) return false;
    if (errno != EINTR) return false;
  }
}

std::string Errno(int e) { return std::strerror(e); }

void SetTimestamping(int fd) noexcept {
  const int on = 1;
  setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on));
}

}  // namespace

std::int64_t MonotonicNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// ---------------------------------------------------------------------------------------------- UDP

UdpEndpoint UdpEndpoint::Parse(const std::string& text) {
  UdpEndpoint e;
  std::string port = text;
  if (const auto colon = text.rfind(':'); colon != std::string::npos) {
    if (colon > 0) e.host = text.substr(0, colon);
    port = text.substr(colon + 1);
  }
  if (e.host == "localhost") e.host = "127.0.0.1";
  in_addr a{};
  if (inet_pton(AF_INET, e.host.c_str(), &a) != 1)
    throw std::invalid_argument("'" + text + "': expected an IPv4 address HOST:PORT, got host '" + e.host + "'");
  if (port.empty() || port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 ||
      std::stol(port) > 65535)
    throw std::invalid_argument("'" + text + "': expected HOST:PORT with a port in 0..65535");
  e.port = static_cast<std::uint16_t>(std::stol(port));
  return e;
}

UdpTransport::UdpTransport(UdpEndpoint local, UdpEndpoint remote)
    : local_(std::move(local)), remote_(std::move(remote)) {
  set_remote(remote_);
}

void UdpTransport::set_remote(const UdpEndpoint& remote) {
  remote_ = remote;
  remote_addr_ = {};
  remote_addr_.sin_family = AF_INET;
  remote_addr_.sin_port = htons(remote_.port);
  inet_pton(AF_INET, remote_.host.c_str(), &remote_addr_.sin_addr);
  name_ = "udp:" + local_.str() + "," + remote_.str();
}

void UdpTransport::Open(std::span<const std::uint32_t> /*receive_ids*/) {
  Close();
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) throw std::runtime_error(name_ + ": socket: " + Errno(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(local_.port);
  inet_pton(AF_INET, local_.host.c_str(), &addr.sin_addr);
  if (bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error(name_ + ": cannot bind " + local_.str() + ": " + Errno(e) +
                             (e == EADDRINUSE ? " (another rigmpc on this port?)" : ""));
  }
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  local_port_ = ntohs(addr.sin_port);
  if (local_.port == 0) {
    local_.port = local_port_;
    name_ = "udp:" + local_.str() + "," + remote_.str();
  }
  SetTimestamping(fd);
  fd_ = fd;
}

bool UdpTransport::Send(const CanFrame& f) noexcept {
  if (fd_ < 0) return false;
  std::uint8_t buf[kUdpFrameBytes];
  PackUdpFrame(f, std::span<std::uint8_t, kUdpFrameBytes>(buf));
  const ssize_t n = sendto(fd_, buf, sizeof(buf), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&remote_addr_),
                           sizeof(remote_addr_));
  if (n != static_cast<ssize_t>(sizeof(buf))) {
    ++stats_.send_errors;
    stats_.last_errno = errno;
    return false;
  }
  ++stats_.sent;
  return true;
}

ReceiveStatus UdpTransport::Receive(CanFrame& f, std::int64_t deadline_ns, std::int64_t& rx_ns) noexcept {
  if (fd_ < 0) return ReceiveStatus::kError;
  for (;;) {
    std::uint8_t buf[64];
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    sockaddr_in from{};
    iovec iov{buf, sizeof(buf)};
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof(from);
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n >= 0) {
      // The sender first: nothing from elsewhere is even parsed.
      if (!FromPeer(from, msg.msg_namelen)) {
        ++stats_.foreign;
        continue;
      }
      if ((msg.msg_flags & MSG_TRUNC) ||
          !UnpackUdpFrame(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)), f)) {
        ++stats_.malformed;
        continue;
      }
      if (f.id & kCanErrFlag) {  // a UDP link has no bus whose controller could report errors
        ++stats_.error_frames;
        continue;
      }
      rx_ns = ReceiveTimeNs(msg);
      ++stats_.received;
      return ReceiveStatus::kFrame;
    }
    if (errno == EINTR) continue;
    // An ICMP port-unreachable from an earlier send shows up here; the peer may come back.
    if (errno == ECONNREFUSED) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      stats_.last_errno = errno;
      return ReceiveStatus::kError;
    }
    if (!WaitReadable(fd_, deadline_ns)) return ReceiveStatus::kTimeout;
  }
}

bool UdpTransport::FromPeer(const sockaddr_in& from, socklen_t len) const noexcept {
  return len >= sizeof(sockaddr_in) && from.sin_family == AF_INET &&
         from.sin_addr.s_addr == remote_addr_.sin_addr.s_addr && from.sin_port == remote_addr_.sin_port;
}

void UdpTransport::Close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

// ----------------------------------------------------------------------------------------- SocketCAN

SocketCanTransport::SocketCanTransport(std::string interface)
    : iface_(std::move(interface)), name_("can:" + iface_) {}

void SocketCanTransport::Open(std::span<const std::uint32_t> receive_ids) {
  Close();
  if (iface_.empty() || iface_.size() >= IFNAMSIZ)
    throw std::runtime_error(name_ + ": not a valid interface name");
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    throw std::runtime_error(name_ + ": cannot open a CAN_RAW socket: " + Errno(e) +
                             (e == EAFNOSUPPORT || e == EPROTONOSUPPORT
                                  ? " (load the kernel modules: modprobe can can-raw)"
                                  : ""));
  }
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, iface_.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd, SIOCGIFINDEX, &ifr) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error(name_ + ": no such CAN interface (" + Errno(e) + "); list them with `ip -details link show type can`");
  }
  const int index = ifr.ifr_ifindex;
  if (ioctl(fd, SIOCGIFFLAGS, &ifr) == 0 && !(ifr.ifr_flags & IFF_UP)) {
    ::close(fd);
    throw std::runtime_error(name_ + ": interface is down; bring it up with `ip link set " + iface_ +
                             " up type can bitrate 1000000` (needs CAP_NET_ADMIN)");
  }
  std::vector<can_filter> filters;
  for (std::uint32_t id : receive_ids) filters.push_back({id & CAN_SFF_MASK, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                 static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error(name_ + ": CAN_RAW_FILTER: " + Errno(e));
  }
  const can_err_mask_t err_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_BUSERROR |
                                  CAN_ERR_RESTARTED | CAN_ERR_PROT | CAN_ERR_ACK;
  setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask));
  SetTimestamping(fd);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = index;
  if (bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error(name_ + ": bind: " + Errno(e));
  }
  fd_ = fd;
}

bool SocketCanTransport::Send(const CanFrame& f) noexcept {
  if (fd_ < 0) return false;
  can_frame cf{};
  cf.can_id = f.id;
  cf.len = f.len;
  std::memcpy(cf.data, f.data.data(), 8);
  const ssize_t n = ::write(fd_, &cf, sizeof(cf));
  if (n != static_cast<ssize_t>(sizeof(cf))) {
    ++stats_.send_errors;   // ENOBUFS: the transmit queue is full (bus-off, no ACK); ENETDOWN
    stats_.last_errno = errno;
    return false;
  }
  ++stats_.sent;
  return true;
}

ReceiveStatus SocketCanTransport::Receive(CanFrame& f, std::int64_t deadline_ns, std::int64_t& rx_ns) noexcept {
  if (fd_ < 0) return ReceiveStatus::kError;
  for (;;) {
    can_frame cf{};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + 64];
    iovec iov{&cf, sizeof(cf)};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n >= 0) {
      if (n != static_cast<ssize_t>(sizeof(cf)) || cf.len > 8) {  // a CAN FD frame or garbage
        ++stats_.malformed;
        continue;
      }
      f.id = cf.can_id;
      f.len = cf.len;
      std::memcpy(f.data.data(), cf.data, 8);
      rx_ns = ReceiveTimeNs(msg);
      ++stats_.received;
      return ReceiveStatus::kFrame;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      stats_.last_errno = errno;
      return ReceiveStatus::kError;
    }
    if (!WaitReadable(fd_, deadline_ns)) return ReceiveStatus::kTimeout;
  }
}

void SocketCanTransport::Close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

// ------------------------------------------------------------------------------------------ factory

std::unique_ptr<FrameTransport> MakeTransport(const std::string& spec, const std::string& default_local,
                                              const std::string& default_remote) {
  if (spec == "udp" || spec.rfind("udp:", 0) == 0) {
    const std::string rest = spec.size() > 4 ? spec.substr(4) : "";
    const auto comma = rest.find(',');
    if (!rest.empty() && comma == std::string::npos)
      throw std::invalid_argument("--plant " + spec + ": expected udp:LOCAL,REMOTE (HOST:PORT each; either may be empty)");
    const std::string local = comma == std::string::npos ? "" : rest.substr(0, comma);
    const std::string remote = comma == std::string::npos ? "" : rest.substr(comma + 1);
    return std::make_unique<UdpTransport>(UdpEndpoint::Parse(local.empty() ? default_local : local),
                                          UdpEndpoint::Parse(remote.empty() ? default_remote : remote));
  }
  if (spec.rfind("can:", 0) == 0) {
    const std::string iface = spec.substr(4);
    if (iface.empty() || iface.size() >= IFNAMSIZ)
      throw std::invalid_argument("--plant " + spec + ": expected can:IFACE, e.g. can:can0");
    return std::make_unique<SocketCanTransport>(iface);
  }
  throw std::invalid_argument("--plant must be udp:LOCAL,REMOTE or can:IFACE, got '" + spec + "'");
}

}  // namespace rigmpc
