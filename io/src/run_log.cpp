#include "rigmpc/io/run_log.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

const char* const kRunLogHeader =
    "t,r,y,y_hat,d_hat,u1,u2,brake,solve_us,qp_status,qp_iter,late_us,y_true,delay_hat,shaft_fraction_hat,"
    "friction_size_hat,control_status,sample_status,supervisor_state";

namespace {

constexpr std::size_t kRowBytes = 512;
constexpr std::size_t kBatchBytes = 64 * 1024;   // rows per write(2): a drain period is ~4 rows

const char* FileKind(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISBLK(mode)) return "a block device";
  return "not a regular file";
}

// Opens without blocking: open(2) of a FIFO for writing would wait for a reader before the run.
int OpenLog(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOCTTY | O_NONBLOCK, 0644);
  if (fd < 0) {
    const int e = errno;
    if (e == ENXIO)
      throw std::runtime_error("the run log " + path + " is a FIFO with no reader: the log must be a file");
    throw std::runtime_error("cannot create the run log " + path + ": " + std::strerror(e));
  }
  struct stat st {};
  if (fstat(fd, &st) != 0 || !(S_ISREG(st.st_mode) || S_ISCHR(st.st_mode))) {
    const std::string kind = FileKind(st.st_mode);
    ::close(fd);
    throw std::runtime_error("the run log " + path + " is " + kind +
                             ": the log must be a regular file (or a device such as /dev/null)");
  }
  const int flags = fcntl(fd, F_GETFL);
  if (flags >= 0) fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  return fd;
}

char* PutDouble(char* p, char* end, double v) noexcept {
  if (std::isnan(v)) {
    std::memcpy(p, "nan", 3);
    return p + 3;
  }
  const auto r = std::to_chars(p, end, v);  // shortest form that reads back exactly
  return r.ec == std::errc() ? r.ptr : p;
}

char* PutInt(char* p, char* end, long v) noexcept {
  const auto r = std::to_chars(p, end, v);
  return r.ec == std::errc() ? r.ptr : p;
}

enum Column : int {
  kT, kR, kY, kYHat, kDHat, kU1, kU2, kBrake, kSolveUs, kQpStatus, kQpIter, kLateUs,
  kYTrue, kDelayHat, kShaftFractionHat, kFrictionSizeHat, kControlStatus, kSampleStatus, kSupervisorState, kColumns
};
constexpr std::array<const char*, kColumns> kNames = {
    "t", "r", "y", "y_hat", "d_hat", "u1", "u2", "brake", "solve_us", "qp_status", "qp_iter", "late_us",
    "y_true", "delay_hat", "shaft_fraction_hat", "friction_size_hat", "control_status", "sample_status",
    "supervisor_state"};
constexpr int kRequired = kLateUs + 1;

std::vector<std::string_view> SplitCsv(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  for (auto& f : out) {
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t' || f.back() == '\r')) f.remove_suffix(1);
  }
  return out;
}

// One data row; throws ConfigError prefixed with `where`. prev_t: the time of the row before.
TickRecord ParseRow(const std::string& line, const std::array<int, kColumns>& index, std::size_t header_fields,
                    const std::string& where, const RunLogReadOptions& options, double& prev_t) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const auto fields = SplitCsv(line);
  std::array<double, kColumns> v;
  v.fill(kNaN);
  for (int c = 0; c < kColumns; ++c) {
    const int i = index[static_cast<std::size_t>(c)];
    const char* name = kNames[static_cast<std::size_t>(c)];
    if (i < 0) continue;
    if (static_cast<std::size_t>(i) >= fields.size())
      throw ConfigError(where + "missing column '" + name + "' (the row has " + std::to_string(fields.size()) +
                        " fields, the header " + std::to_string(header_fields) + ")");
    const std::string_view f = fields[static_cast<std::size_t>(i)];
    double x = 0;
    const auto r = std::from_chars(f.data(), f.data() + f.size(), x);
    if (r.ec != std::errc() || r.ptr != f.data() + f.size())
      throw ConfigError(where + "column '" + name + "': not a number: '" + std::string(f) + "'");
    v[static_cast<std::size_t>(c)] = x;
  }
  for (int c = 0; c < kRequired; ++c) {
    const double x = v[static_cast<std::size_t>(c)];
    const bool nan_ok = c == kY && options.allow_missing_samples;
    if (std::isnan(x) && !nan_ok)
      throw ConfigError(where + "NaN in column '" + kNames[static_cast<std::size_t>(c)] + "'" +
                        (c == kY ? " (a missing sample; pass allow_missing_samples to keep such rows)" : ""));
  }
  TickRecord rec;
  rec.t = v[kT];
  if (!(rec.t > prev_t))
    throw ConfigError(where + "time t = " + std::string(fields[static_cast<std::size_t>(index[kT])]) +
                      " does not increase (the row before has t = " + std::to_string(prev_t) + ")");
  prev_t = rec.t;
  rec.r = v[kR];
  rec.y = v[kY];
  rec.y_hat = v[kYHat];
  rec.d_hat = v[kDHat];
  rec.u1 = v[kU1];
  rec.u2 = v[kU2];
  rec.brake = v[kBrake];
  rec.solve_us = v[kSolveUs];
  const auto small = [&](int c) {
    const double x = v[static_cast<std::size_t>(c)];
    return static_cast<std::uint8_t>(std::isfinite(x) && x >= 0 && x <= 255 ? x : 0);
  };
  rec.qp_status = small(kQpStatus);
  rec.qp_iter = static_cast<int>(std::clamp(v[kQpIter], -1e9, 1e9));
  rec.late_us = v[kLateUs];
  rec.y_true = v[kYTrue];
  rec.control_status = small(kControlStatus);
  rec.sample_status = small(kSampleStatus);
  rec.supervisor_state = small(kSupervisorState);
  rec.delay_hat = v[kDelayHat];
  rec.shaft_fraction_hat = v[kShaftFractionHat];
  rec.friction_size_hat = v[kFrictionSizeHat];
  return rec;
}

}  // namespace

std::size_t FormatRunLogRow(const TickRecord& r, char* buf, std::size_t size) noexcept {
  if (size < kRowBytes) return 0;
  char* p = buf;
  char* end = buf + size;
  const double doubles[] = {r.t, r.r, r.y, r.y_hat, r.d_hat, r.u1, r.u2, r.brake, r.solve_us};
  for (double v : doubles) {
    p = PutDouble(p, end, v);
    *p++ = ',';
  }
  p = PutInt(p, end, r.qp_status);
  *p++ = ',';
  p = PutInt(p, end, r.qp_iter);
  *p++ = ',';
  p = PutDouble(p, end, r.late_us);
  *p++ = ',';
  // The learnt values before the status columns: the row ends in a one-digit field, so that a row
  // cut short by a kill never reads as a whole one (ReadRunLog leaves it out).
  for (double v : {r.y_true, r.delay_hat, r.shaft_fraction_hat, r.friction_size_hat}) {
    p = PutDouble(p, end, v);
    *p++ = ',';
  }
  p = PutInt(p, end, r.control_status);
  *p++ = ',';
  p = PutInt(p, end, r.sample_status);
  *p++ = ',';
  p = PutInt(p, end, r.supervisor_state);
  return static_cast<std::size_t>(p - buf);
}

RunLogger::RunLogger(const std::string& path, const LoggerConfig& config)
    : path_(path),
      cfg_(config),
      ring_(static_cast<std::size_t>(config.ring_capacity)),
      batch_(std::make_unique<char[]>(kBatchBytes)),
      fd_(OpenLog(path)) {
  const std::string header = std::string(kRunLogHeader) + "\n";
  if (!WriteAll(header.data(), header.size())) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("cannot write the run log " + path + ": " + std::strerror(write_errno_.load()));
  }
  writer_ = std::thread([this] { WriterLoop(); });
}

RunLogger::~RunLogger() {
  try {
    Close();
  } catch (...) {
    // A failed write was already counted; a destructor must not throw.
  }
}

void RunLogger::Push(const TickRecord& r) noexcept {
  pushed_.fetch_add(1, std::memory_order_relaxed);
  if (!ring_.TryPush(r)) dropped_.fetch_add(1, std::memory_order_relaxed);
}

bool RunLogger::WriteAll(const char* data, std::size_t size) noexcept {
  if (write_errno_.load(std::memory_order_relaxed) != 0) return false;  // nothing after a failure
  while (size > 0) {
    const ssize_t n = ::write(fd_, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      write_errno_.store(n < 0 ? errno : EIO);
      return false;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

void RunLogger::Drain() noexcept {
  TickRecord r;
  std::size_t used = 0;
  long rows = 0;
  const auto flush = [&] {
    if (used > 0 && WriteAll(batch_.get(), used)) written_.fetch_add(rows, std::memory_order_relaxed);
    used = 0;
    rows = 0;
  };
  while (ring_.TryPop(r)) {
    if (used + kRowBytes + 1 > kBatchBytes) flush();
    const std::size_t n = FormatRunLogRow(r, batch_.get() + used, kRowBytes);
    batch_[used + n] = '\n';
    used += n + 1;
    ++rows;
  }
  flush();
}

void RunLogger::WriterLoop() noexcept {
  const auto period = std::chrono::duration<double>(cfg_.drain_period);
  while (!stop_.load(std::memory_order_acquire)) {
    Drain();
    std::this_thread::sleep_for(period);
  }
  Drain();
}

void RunLogger::Close() {
  if (closed_) return;
  closed_ = true;
  stop_.store(true, std::memory_order_release);
  if (writer_.joinable()) writer_.join();
  Drain();  // anything pushed after the writer's last pass
  int err = write_errno_.load();
  if (::close(fd_) != 0 && err == 0) err = errno;
  fd_ = -1;
  if (err != 0) throw std::runtime_error("writing the run log " + path_ + " failed: " + std::strerror(err));
}

std::vector<TickRecord> ReadRunLog(const std::string& path, const RunLogReadOptions& options) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot be read");
  std::string line;
  if (!std::getline(in, line)) throw ConfigError(path + ":1: empty file, expected the header " + kRunLogHeader);
  const auto header = SplitCsv(line);
  std::array<int, kColumns> index;
  index.fill(-1);
  for (std::size_t i = 0; i < header.size(); ++i)
    for (int c = 0; c < kColumns; ++c)
      if (header[i] == kNames[static_cast<std::size_t>(c)]) index[static_cast<std::size_t>(c)] = static_cast<int>(i);
  for (int c = 0; c < kRequired; ++c)
    if (index[static_cast<std::size_t>(c)] < 0)
      throw ConfigError(path + ":1: missing column '" + kNames[static_cast<std::size_t>(c)] +
                        "' (a run log needs at least t,r,y,y_hat,d_hat,u1,u2,brake,solve_us,qp_status,qp_iter,late_us)");

  std::vector<TickRecord> records;
  long row = 1;
  double prev_t = -std::numeric_limits<double>::infinity();
  while (std::getline(in, line)) {
    ++row;
    const bool unterminated = in.eof();  // the line ended at the end of the file, not at a newline
    if (line.empty() || line == "\r") continue;
    try {
      records.push_back(ParseRow(line, index, header.size(), path + ":" + std::to_string(row) + ": ", options, prev_t));
    } catch (const ConfigError& e) {
      if (!unterminated) throw;
      const std::string warning = std::string(e.what()) +
                                  " (the last row, cut short: no newline at the end; the writer was killed?): left out";
      if (options.warnings) options.warnings->push_back(warning);
      else std::cerr << "rigmpc: warning: " << warning << "\n";
    }
  }
  return records;
}

}  // namespace rigmpc
