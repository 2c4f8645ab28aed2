#pragma once
// One CAN frame as every transport carries it, and its UDP form (docs/design.md, "UDP transport"):
// 16 bytes in the layout of Linux's `struct can_frame`: uint32 can_id (little-endian), uint8 len,
// 3 bytes padding, 8 data bytes. The id keeps Linux's flag bits (extended, remote, error frame).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace rigmpc {

inline constexpr std::uint32_t kCanEffFlag = 0x80000000U;  // extended 29-bit id
inline constexpr std::uint32_t kCanRtrFlag = 0x40000000U;  // remote transmission request
inline constexpr std::uint32_t kCanErrFlag = 0x20000000U;  // error frame (SocketCAN)
inline constexpr std::uint32_t kCanSffMask = 0x000007FFU;
inline constexpr std::uint32_t kCanEffMask = 0x1FFFFFFFU;

// Error-frame classes in the id of an error frame (linux/can/error.h).
inline constexpr std::uint32_t kCanErrTxTimeout = 0x00000001U;
inline constexpr std::uint32_t kCanErrCrtl = 0x00000004U;      // controller problem, data[1] details
inline constexpr std::uint32_t kCanErrBusOff = 0x00000040U;
inline constexpr std::uint32_t kCanErrBusError = 0x00000080U;
inline constexpr std::uint32_t kCanErrRestarted = 0x00000100U;

struct CanFrame {
  std::uint32_t id{};             // COB-ID plus flag bits
  std::uint8_t len{};             // 0..8
  std::array<std::uint8_t, 8> data{};
};

inline constexpr std::size_t kUdpFrameBytes = 16;

/// Writes `f` in the 16-byte wire layout (padding zero). Real-time safe.
constexpr void PackUdpFrame(const CanFrame& f, std::span<std::uint8_t, kUdpFrameBytes> out) noexcept {
  out[0] = static_cast<std::uint8_t>(f.id);
  out[1] = static_cast<std::uint8_t>(f.id >> 8);
  out[2] = static_cast<std::uint8_t>(f.id >> 16);
  out[3] = static_cast<std::uint8_t>(f.id >> 24);
  out[4] = f.len;
  out[5] = out[6] = out[7] = 0;
  for (std::size_t i = 0; i < 8; ++i) out[8 + i] = f.data[i];
}

/// Reads the 16-byte wire layout; false (and `f` untouched) for a datagram of another size or a
/// length above 8. Real-time safe.
constexpr bool UnpackUdpFrame(std::span<const std::uint8_t> in, CanFrame& f) noexcept {
  if (in.size() != kUdpFrameBytes || in[4] > 8) return false;
  f.id = static_cast<std::uint32_t>(in[0]) | static_cast<std::uint32_t>(in[1]) << 8 |
         static_cast<std::uint32_t>(in[2]) << 16 | static_cast<std::uint32_t>(in[3]) << 24;
  f.len = in[4];
  for (std::size_t i = 0; i < 8; ++i) f.data[i] = in[8 + i];
  return true;
}

}  // namespace rigmpc
