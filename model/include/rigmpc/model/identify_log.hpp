#pragma once
// The input-output log that identification reads: one row per tick with the time, both motor
// commands and the measured speed. A CSV with a header; the columns t, u1, u2 and y are required,
// in any order, and any other column (a run log's r, y_hat, ...) is ignored, except a run log's
// sample_status: a run log's rows without a usable sample (a status other than 0, or y NaN) are
// skipped.
//
// model/ cannot use io/'s log reader (dependencies point one way), so this is a small reader of its
// own. Errors are ConfigError and name the path, and for bad data the line and row:
//   `log.csv:7: row 6: y: not a number: 'nan'`.

#include <iosfwd>
#include <string>
#include <vector>

#include "rigmpc/model/record_sink.hpp"

namespace rigmpc {

struct IdentLog {
  std::vector<double> t;    // [s], strictly increasing
  std::vector<double> u1;   // command applied from t on [V]
  std::vector<double> u2;
  std::vector<double> y;    // speed measured at t [V]

  std::size_t size() const noexcept { return t.size(); }
  const std::vector<double>& u(int motor) const { return motor == 1 ? u1 : u2; }
  void Push(double time, double c1, double c2, double speed) {
    t.push_back(time);
    u1.push_back(c1);
    u2.push_back(c2);
    y.push_back(speed);
  }
};

/// The tick loop's records as an identification log: every tick with a fresh sample (y finite), its
/// commands as written. Push never allocates: what does not fit the capacity is dropped and counted.
class IdentLogSink final : public RecordSink {
 public:
  explicit IdentLogSink(std::size_t capacity);
  void Push(const TickRecord& r) noexcept override;
  const IdentLog& log() const noexcept { return log_; }
  long dropped() const noexcept { return dropped_; }

 private:
  IdentLog log_;
  long dropped_{};
};

/// Reads a CSV log; a missing path, a directory, a missing column, a row that is not a number
/// (NaN or inf included), a short row or a time that does not increase is a ConfigError.
IdentLog LoadIdentLog(const std::string& path);
/// The same from a stream, with `name` in the messages.
IdentLog ParseIdentLog(std::istream& in, const std::string& name);
/// Writes t,u1,u2,y (the format LoadIdentLog reads).
void WriteIdentLog(const IdentLog& log, const std::string& path);

}  // namespace rigmpc
