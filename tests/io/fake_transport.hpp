#pragma once
// An in-memory FrameTransport for tests of the protocol logic: frames queued with Inject() are
// received in order, with the time of Inject() as their receive time (as a kernel stamps a frame
// when it arrives, not when it is read); frames sent are kept in sent(). A `responder` may answer
// each sent frame.

#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "rigmpc/io/transport.hpp"

namespace rigmpc::test {

class FakeTransport final : public FrameTransport {
 public:
  std::function<void(const CanFrame&, FakeTransport&)> responder;

  void Open(std::span<const std::uint32_t> ids) override {
    open_ = true;
    filters.assign(ids.begin(), ids.end());
  }
  bool Send(const CanFrame& f) noexcept override {
    if (!open_) return false;
    sent.push_back(f);
    ++stats_.sent;
    if (responder) responder(f, *this);
    return true;
  }
  ReceiveStatus Receive(CanFrame& f, std::int64_t, std::int64_t& rx_ns) noexcept override {
    if (inbox.empty()) return ReceiveStatus::kTimeout;
    f = inbox.front().frame;
    rx_ns = inbox.front().rx_ns;
    inbox.pop_front();
    ++stats_.received;
    return ReceiveStatus::kFrame;
  }
  void Close() noexcept override { open_ = false; }
  bool is_open() const noexcept override { return open_; }
  const std::string& name() const noexcept override { return name_; }
  void Inject(const CanFrame& f) { inbox.push_back({f, MonotonicNs()}); }

  struct Queued {
    CanFrame frame;
    std::int64_t rx_ns;
  };
  std::deque<Queued> inbox;
  std::vector<CanFrame> sent;
  std::vector<std::uint32_t> filters;

 private:
  bool open_{false};
  std::string name_{"fake"};
};

inline CanFrame Frame(std::uint32_t id, std::initializer_list<int> bytes) {
  CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (int b : bytes) f.data[i++] = static_cast<std::uint8_t>(b);
  return f;
}

}  // namespace rigmpc::test
