// The UDP transport delivers only what its configured peer sends (address and port), never an
// error frame, and counts the rest by reason.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "udp_helpers.hpp"

namespace rigmpc {
namespace {

using test::Loopback;
using test::Ports;

// Sends `bytes` from host:port (0: ephemeral) to 127.0.0.1:to; false if it cannot bind.
bool SendFrom(const char* host, std::uint16_t port, std::uint16_t to, const void* bytes, std::size_t size) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  inet_pton(AF_INET, host, &a.sin_addr);
  const bool bound = bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) == 0;
  sockaddr_in dst{};
  dst.sin_family = AF_INET;
  dst.sin_port = htons(to);
  dst.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (bound) sendto(fd, bytes, size, 0, reinterpret_cast<const sockaddr*>(&dst), sizeof(dst));
  close(fd);
  return bound;
}

bool SendFrameFrom(const char* host, std::uint16_t port, std::uint16_t to, const CanFrame& f) {
  std::uint8_t buf[kUdpFrameBytes];
  PackUdpFrame(f, std::span<std::uint8_t, kUdpFrameBytes>(buf));
  return SendFrom(host, port, to, buf, sizeof(buf));
}

CanFrame Sensors() {
  CanFrame f;
  f.id = 0x190;
  f.len = 8;
  f.data = {0, 0, 0, 0, 0, 0, 0, 1};
  return f;
}

ReceiveStatus ReceiveOne(UdpTransport& t, CanFrame& f) {
  std::int64_t rx = 0;
  return t.Receive(f, MonotonicNs() + 50'000'000, rx);
}

TEST(UdpPeer, OnlyThePeersAddressAndPortAreDelivered) {
  const Ports p;
  UdpTransport controller(Loopback(p.controller), Loopback(p.rig));
  controller.Open({});
  ASSERT_TRUE(SendFrameFrom("127.0.0.2", p.rig, p.controller, Sensors())) << "cannot bind 127.0.0.2";  // another host
  ASSERT_TRUE(SendFrameFrom("127.0.0.1", 0, p.controller, Sensors()));          // another port on this host
  CanFrame f;
  EXPECT_EQ(ReceiveOne(controller, f), ReceiveStatus::kTimeout);
  EXPECT_EQ(controller.stats().foreign, 2);
  EXPECT_EQ(controller.stats().received, 0);
  ASSERT_TRUE(SendFrameFrom("127.0.0.1", p.rig, p.controller, Sensors()));     // the peer
  ASSERT_EQ(ReceiveOne(controller, f), ReceiveStatus::kFrame);
  EXPECT_EQ(f.id, 0x190U);
  EXPECT_EQ(controller.stats().received, 1);
}

TEST(UdpPeer, JunkFromThePeerIsMalformed) {
  const Ports p;
  UdpTransport controller(Loopback(p.controller), Loopback(p.rig));
  controller.Open({});
  const char junk[15] = {};
  ASSERT_TRUE(SendFrom("127.0.0.1", p.rig, p.controller, junk, sizeof(junk)));
  CanFrame f;
  EXPECT_EQ(ReceiveOne(controller, f), ReceiveStatus::kTimeout);
  EXPECT_EQ(controller.stats().malformed, 1);
  EXPECT_EQ(controller.stats().foreign, 0);
}

TEST(UdpPeer, ErrorFramesAreNeverDelivered) {
  // Only a local CAN controller makes error frames; over UDP one is forged or a bug, even from the peer.
  const Ports p;
  UdpTransport controller(Loopback(p.controller), Loopback(p.rig));
  controller.Open({});
  CanFrame bus_off;
  bus_off.id = kCanErrFlag | kCanErrBusOff;
  bus_off.len = 8;
  ASSERT_TRUE(SendFrameFrom("127.0.0.1", p.rig, p.controller, bus_off));
  CanFrame f;
  EXPECT_EQ(ReceiveOne(controller, f), ReceiveStatus::kTimeout);
  EXPECT_EQ(controller.stats().error_frames, 1);
}

TEST(UdpPeer, SetRemoteMovesTheAcceptedSource) {
  const Ports p;
  const std::uint16_t other = test::FreeUdpPort();
  UdpTransport controller(Loopback(p.controller), Loopback(p.rig));
  controller.Open({});
  controller.set_remote(Loopback(other));
  ASSERT_TRUE(SendFrameFrom("127.0.0.1", p.rig, p.controller, Sensors()));
  ASSERT_TRUE(SendFrameFrom("127.0.0.1", other, p.controller, Sensors()));
  CanFrame f;
  EXPECT_EQ(ReceiveOne(controller, f), ReceiveStatus::kFrame);
  EXPECT_EQ(ReceiveOne(controller, f), ReceiveStatus::kTimeout);
  EXPECT_EQ(controller.stats().foreign, 1);
}

}  // namespace
}  // namespace rigmpc
