#pragma once
// Where the tick loop (control/run_loop.hpp) sends each tick's record. It lives in model/ so that
// io/'s logger can implement it without io/ depending on control/ (docs/design.md, "Layout").

#include "rigmpc/model/tick_record.hpp"

namespace rigmpc {

/// Push must be real-time safe: no allocation, no lock, no blocking.
class RecordSink {
 public:
  virtual ~RecordSink() = default;
  virtual void Push(const TickRecord& r) noexcept = 0;
};

}  // namespace rigmpc
