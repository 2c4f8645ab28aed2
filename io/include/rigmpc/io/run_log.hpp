#pragma once
// The run log (docs/design.md, "Run log"): one CSV row per tick, header first, columns
//   t,r,y,y_hat,d_hat,u1,u2,brake,solve_us,qp_status,qp_iter,late_us
// then the extra columns y_true, what the estimator has learnt (delay_hat,shaft_fraction_hat,
// friction_size_hat) and control_status,sample_status,supervisor_state.
//
// RunLogger is the tick loop's RecordSink: Push() copies the record into a lock-free single-producer
// single-consumer ring and never blocks (a full ring drops the record and counts it); a writer thread
// drains the ring to the file every drain period, in whole rows, with write(2) and no user-space
// buffer, so that a SIGKILL loses at most the last drain period and cuts at most the last row.
// Close() (and the destructor) stop the thread and write what is left, on every exit path.
// ReadRunLog() reads such a file back, a cut last row included.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "rigmpc/io/io_config.hpp"
#include "rigmpc/model/record_sink.hpp"
#include "rigmpc/model/tick_record.hpp"

namespace rigmpc {

/// The header line, without the newline.
extern const char* const kRunLogHeader;

/// A bounded lock-free queue for one producer thread and one consumer thread. Capacity is rounded
/// up to a power of two. TryPush/TryPop are wait-free and allocate nothing.
template <class T>
class SpscRing {
 public:
  explicit SpscRing(std::size_t capacity) {
    std::size_t n = 2;
    while (n < capacity) n <<= 1;
    slots_ = std::make_unique<T[]>(n);
    mask_ = n - 1;
  }
  bool TryPush(const T& v) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ > mask_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ > mask_) return false;
    }
    slots_[head & mask_] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  bool TryPop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    out = slots_[tail & mask_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }
  std::size_t capacity() const noexcept { return mask_ + 1; }

 private:
  std::unique_ptr<T[]> slots_;
  std::size_t mask_{};
  alignas(64) std::atomic<std::size_t> head_{0};   // written by the producer
  std::size_t tail_cache_{0};                      // producer's view of tail_
  alignas(64) std::atomic<std::size_t> tail_{0};   // written by the consumer
  std::size_t head_cache_{0};                      // consumer's view of head_
};

/// Formats one record as a CSV line (no newline) into buf; returns its length. Exposed for tests.
std::size_t FormatRunLogRow(const TickRecord& r, char* buf, std::size_t size) noexcept;

class RunLogger final : public RecordSink {
 public:
  /// Creates the file, writes the header and starts the writer thread. Throws std::runtime_error
  /// naming the path, before any tick, when the file cannot be created or the header not written
  /// (a full disk, /dev/full), and for a FIFO or a socket: a pipe's reader could stall the writer
  /// or end the process with SIGPIPE. Regular files and character devices (/dev/null) are logs.
  explicit RunLogger(const std::string& path, const LoggerConfig& config = {});
  ~RunLogger() override;
  RunLogger(const RunLogger&) = delete;
  RunLogger& operator=(const RunLogger&) = delete;

  /// Real-time safe; never blocks.
  void Push(const TickRecord& r) noexcept override;
  /// Drains and closes; idempotent. Throws std::runtime_error if a write failed (after the first
  /// failure nothing more is written).
  void Close();

  long pushed() const noexcept { return pushed_.load(std::memory_order_relaxed); }
  long dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  /// Rows the kernel has taken.
  long written() const noexcept { return written_.load(std::memory_order_relaxed); }
  const std::string& path() const noexcept { return path_; }

 private:
  void Drain() noexcept;
  bool WriteAll(const char* data, std::size_t size) noexcept;
  void WriterLoop() noexcept;

  std::string path_;
  LoggerConfig cfg_;
  SpscRing<TickRecord> ring_;
  std::unique_ptr<char[]> batch_;   // whole rows of one write(2)
  int fd_{-1};
  std::atomic<bool> stop_{false};
  std::atomic<long> pushed_{0};
  std::atomic<long> dropped_{0};
  std::atomic<long> written_{0};
  std::atomic<int> write_errno_{0};
  std::thread writer_;
  bool closed_{false};
};

struct RunLogReadOptions {
  /// Accept NaN in y (ticks whose sample was missing or invalid); otherwise such a row is an error.
  bool allow_missing_samples{false};
  /// Where the warnings go ("PATH:ROW: ..."); nullptr: to stderr.
  std::vector<std::string>* warnings{nullptr};
};

/// Reads a run log. The 12 base columns are required (any order, more columns allowed; missing
/// extras read as NaN or 0). Throws ConfigError "PATH:ROW: ..." for a missing column, a row with
/// too few fields, a field that is not a number, a NaN where a number is required and a time that
/// does not increase. A last row that does not end in a newline and does not read is a row the
/// writer was killed in: it is left out with a warning.
std::vector<TickRecord> ReadRunLog(const std::string& path, const RunLogReadOptions& options = {});

}  // namespace rigmpc
