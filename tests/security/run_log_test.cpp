// The run log under a kill and on files that are not files: whole rows with write(2), a SIGKILL
// loses at most about one drain period, a cut last row reads back with a warning, and an
// unwritable log, a FIFO or a full device fails before the first tick.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <future>
#include <thread>

#include "rigmpc/io/run_log.hpp"
#include "rigmpc/io/transport.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/rigmpc_log_" + std::to_string(getpid()) + "_" + name;
}

TickRecord Record(long k, double pushed_ms) {
  TickRecord r;
  r.t = static_cast<double>(k) * 0.005;
  r.r = 3.0;
  r.y = 2.9 + 1e-3 * static_cast<double>(k % 100);
  r.y_hat = r.y;
  r.u1 = 1.25;
  r.u2 = 0.5;
  r.solve_us = pushed_ms;   // when it was pushed, for the test
  return r;
}

TEST(RunLogKill, ASigkillLosesAtMostAboutOneDrainPeriodAndCutsAtMostTheLastRow) {
  const std::string path = TempPath("killed.csv");
  void* shared = mmap(nullptr, sizeof(std::atomic<long>), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(shared, MAP_FAILED);
  auto* pushed = new (shared) std::atomic<long>(0);
  LoggerConfig cfg;   // 20 ms drain period
  const std::int64_t t0 = MonotonicNs();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {   // the run: a record per millisecond until killed
    RunLogger logger(path, cfg);
    for (long k = 0;; ++k) {
      logger.Push(Record(k, static_cast<double>(MonotonicNs() - t0) * 1e-6));
      pushed->store(k + 1);
      std::this_thread::sleep_for(1ms);
    }
  }
  while (pushed->load() < 300 && MonotonicNs() - t0 < 5'000'000'000) std::this_thread::sleep_for(1ms);
  const double killed_ms = static_cast<double>(MonotonicNs() - t0) * 1e-6;
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  const long n_pushed = pushed->load();
  munmap(shared, sizeof(std::atomic<long>));

  std::vector<std::string> warnings;
  RunLogReadOptions options;
  options.warnings = &warnings;
  const std::vector<TickRecord> rows = ReadRunLog(path, options);
  EXPECT_LE(warnings.size(), 1U);
  ASSERT_FALSE(rows.empty()) << "nothing reached the file";
  for (std::size_t i = 0; i < rows.size(); ++i) ASSERT_DOUBLE_EQ(rows[i].t, static_cast<double>(i) * 0.005) << i;
  const double lost_ms = killed_ms - rows.back().solve_us;
  std::printf("SIGKILL after %ld records: %zu rows on disk, %s; the last row on disk was pushed %.1f ms before the "
              "kill (drain period %.0f ms)\n",
              n_pushed, rows.size(), warnings.empty() ? "no cut row" : "one cut row left out", lost_ms,
              cfg.drain_period * 1e3);
  // One drain period, and what a loaded 2-core machine adds to the writer thread's wake-up.
  EXPECT_LT(lost_ms, cfg.drain_period * 1e3 + 80.0);
}

std::string Header() { return std::string(kRunLogHeader) + "\n"; }

std::string Row(long k) {
  char buf[600];
  const std::size_t n = FormatRunLogRow(Record(k, 0.0), buf, 512);
  return std::string(buf, n);
}

// Every field filled, the learnt ones with their longest digits: a kill can cut the last row
// anywhere, and no cut may read as a whole row with a shortened number.
TEST(RunLogRead, ARowCutAtAnyLengthIsLeftOut) {
  TickRecord full = Record(7, 1.0 / 3.0);
  full.y_true = 2.9123456789012345;
  full.d_hat = -0.3333333333333333;
  full.brake = 0.4;
  full.late_us = 12.345678901234567;
  full.delay_hat = 0.9932007987788908;
  full.shaft_fraction_hat = 0.6658809844190594;
  full.friction_size_hat = 0.8161122510082409;
  full.qp_status = 1;
  full.qp_iter = 17;
  full.control_status = 2;
  full.sample_status = 1;
  full.supervisor_state = 1;
  char buf[600];
  const std::string row(buf, FormatRunLogRow(full, buf, 512));
  const std::string path = TempPath("cut_any.csv");
  for (std::size_t n = 1; n < row.size(); ++n) {
    std::ofstream(path) << Header() << Row(0) << "\n" << row.substr(0, n);
    std::vector<std::string> warnings;
    RunLogReadOptions options;
    options.warnings = &warnings;
    ASSERT_EQ(ReadRunLog(path, options).size(), 1U) << "cut after " << n << " of " << row.size() << ": " << row.substr(0, n);
    ASSERT_EQ(warnings.size(), 1U) << n;
  }
  std::ofstream(path) << Header() << Row(0) << "\n" << row;  // whole, the newline lost
  const auto records = ReadRunLog(path);
  ASSERT_EQ(records.size(), 2U);
  EXPECT_EQ(records[1].friction_size_hat, full.friction_size_hat);
  EXPECT_EQ(records[1].supervisor_state, 1);
  ::unlink(path.c_str());
}

TEST(RunLogRead, ACutLastRowIsLeftOutWithAWarning) {
  const std::string path = TempPath("cut.csv");
  const std::string last = Row(3);
  std::ofstream(path) << Header() << Row(0) << "\n" << Row(1) << "\n" << Row(2) << "\n" << last.substr(0, last.size() / 2);
  std::vector<std::string> warnings;
  RunLogReadOptions options;
  options.warnings = &warnings;
  EXPECT_EQ(ReadRunLog(path, options).size(), 3U);
  ASSERT_EQ(warnings.size(), 1U);
  EXPECT_THAT(warnings[0], HasSubstr(path + ":5: "));
  EXPECT_THAT(warnings[0], HasSubstr("the last row, cut short"));
}

TEST(RunLogRead, AWholeLastRowWithoutNewlineIsKeptAndACutRowInsideIsAnError) {
  const std::string whole = TempPath("whole.csv");
  std::ofstream(whole) << Header() << Row(0) << "\n" << Row(1);
  std::vector<std::string> warnings;
  RunLogReadOptions options;
  options.warnings = &warnings;
  EXPECT_EQ(ReadRunLog(whole, options).size(), 2U);
  EXPECT_TRUE(warnings.empty());
  const std::string inside = TempPath("inside.csv");
  const std::string cut = Row(1).substr(0, 20);
  std::ofstream(inside) << Header() << Row(0) << "\n" << cut << "\n" << Row(2) << "\n";
  EXPECT_THROW(ReadRunLog(inside, options), ConfigError);
}

// Runs `f` on a thread; false if it has not returned within `limit` (then `unblock` frees it).
template <class F, class U>
bool ReturnsWithin(std::chrono::milliseconds limit, F f, U unblock) {
  auto done = std::async(std::launch::async, f);
  if (done.wait_for(limit) == std::future_status::ready) return true;
  unblock();
  done.wait();
  return false;
}

TEST(RunLogOpen, AFifoWithNoReaderFailsAtOnce) {
  const std::string fifo = TempPath("fifo");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  std::string error;
  const bool returned = ReturnsWithin(
      2s,
      [&] {
        try {
          RunLogger logger(fifo);
        } catch (const std::runtime_error& e) {
          error = e.what();
        }
      },
      [&] { close(open(fifo.c_str(), O_RDONLY | O_NONBLOCK)); });
  EXPECT_TRUE(returned) << "opening the FIFO blocked";
  EXPECT_THAT(error, HasSubstr(fifo + " is a FIFO with no reader"));
  unlink(fifo.c_str());
}

TEST(RunLogOpen, AFifoWithAReaderIsRefusedToo) {
  const std::string fifo = TempPath("fifo_read");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const int reader = open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  try {
    RunLogger logger(fifo);
    ADD_FAILURE() << "a FIFO was accepted as the log";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("is a FIFO: the log must be a regular file"));
  }
  close(reader);
  unlink(fifo.c_str());
}

TEST(RunLogOpen, AFullDeviceFailsBeforeTheFirstRecord) {
  if (access("/dev/full", W_OK) != 0) GTEST_SKIP() << "no /dev/full";
  try {
    RunLogger logger("/dev/full");
    ADD_FAILURE() << "the header went to /dev/full without an error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("cannot write the run log /dev/full"));
  }
}

TEST(RunLogOpen, DevNullIsALog) {
  RunLogger logger("/dev/null");
  logger.Push(Record(0, 0.0));
  logger.Close();
  EXPECT_EQ(logger.written(), 1);
}

}  // namespace
}  // namespace rigmpc
