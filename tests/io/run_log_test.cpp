// The logger: lock-free ring, CSV rows that read back exactly, drops counted, flush on close; and
// ReadRunLog's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "rigmpc/io/run_log.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rigmpc_" + std::to_string(getpid()) + "_" + name)).string();
}

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TickRecord Record(long k) {
  TickRecord r;
  r.t = static_cast<double>(k) * 0.005;
  r.r = 3.0;
  r.y = 0.1 * static_cast<double>(k) + 1e-7;
  r.y_hat = r.y - 0.01;
  r.d_hat = -0.3333333333333333;
  r.u1 = 2.5;
  r.u2 = -1.25;
  r.brake = 0.4;
  r.solve_us = 12.5;
  r.qp_status = 1;
  r.qp_iter = 7;
  r.late_us = 33.0;
  r.y_true = std::numeric_limits<double>::quiet_NaN();
  r.sample_status = 0;
  r.supervisor_state = 1;
  r.delay_hat = 0.1 * static_cast<double>(k % 13);
  r.shaft_fraction_hat = 0.73;
  r.friction_size_hat = 1.0 / 3.0;
  return r;
}

TEST(SpscRingTest, FifoAndFull) {
  SpscRing<int> ring(3);
  EXPECT_EQ(ring.capacity(), 4U);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.TryPush(i));
  EXPECT_FALSE(ring.TryPush(99));
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.TryPop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(ring.TryPop(v));
}

TEST(SpscRingTest, TwoThreadsLoseNothingInOrder) {
  SpscRing<long> ring(64);
  constexpr long kN = 200000;
  std::thread producer([&] {
    for (long i = 0; i < kN; ++i)
      while (!ring.TryPush(i)) std::this_thread::yield();
  });
  long expect = 0, v = 0;
  while (expect < kN)
    if (ring.TryPop(v)) {
      ASSERT_EQ(v, expect++);
    }
  producer.join();
}

TEST(RunLoggerTest, RowsReadBackExactly) {
  const std::string path = TempPath("log.csv");
  {
    RunLogger log(path);
    for (long k = 0; k < 1000; ++k) log.Push(Record(k));
  }  // the destructor drains and flushes
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t,r,y,y_hat,d_hat,u1,u2,brake,solve_us,qp_status,qp_iter,late_us", 0), 0U);
  const auto records = ReadRunLog(path);
  ASSERT_EQ(records.size(), 1000U);
  for (long k = 0; k < 1000; ++k) {
    const TickRecord a = Record(k);
    const TickRecord& b = records[static_cast<std::size_t>(k)];
    ASSERT_EQ(a.t, b.t);
    ASSERT_EQ(a.y, b.y);
    ASSERT_EQ(a.d_hat, b.d_hat);
    ASSERT_EQ(a.u2, b.u2);
    ASSERT_EQ(a.qp_iter, b.qp_iter);
    ASSERT_EQ(a.qp_status, b.qp_status);
    ASSERT_TRUE(std::isnan(b.y_true));
    ASSERT_EQ(b.supervisor_state, 1);
    ASSERT_EQ(a.delay_hat, b.delay_hat);
    ASSERT_EQ(a.shaft_fraction_hat, b.shaft_fraction_hat);
    ASSERT_EQ(a.friction_size_hat, b.friction_size_hat);
  }
  std::filesystem::remove(path);
}

TEST(RunLoggerTest, AFullRingDropsAndCountsButNeverBlocks) {
  const std::string path = TempPath("drops.csv");
  LoggerConfig cfg;
  cfg.ring_capacity = 16;
  cfg.drain_period = 0.5;  // the writer sleeps while the loop floods the ring
  RunLogger log(path, cfg);
  for (long k = 0; k < 10000; ++k) log.Push(Record(k));
  // The writer drained at most once (it sleeps 0.5 s between drains): a Push that waited for room
  // would have needed it to drain hundreds of times before the loop could end.
  EXPECT_LE(log.written(), 2 * static_cast<long>(cfg.ring_capacity));
  log.Close();
  EXPECT_EQ(log.pushed(), 10000);
  EXPECT_GT(log.dropped(), 9000);
  EXPECT_EQ(log.written() + log.dropped(), 10000);
  EXPECT_EQ(static_cast<long>(ReadRunLog(path).size()), log.written());
  std::filesystem::remove(path);
}

TEST(RunLoggerTest, UnwritablePathNamesIt) {
  try {
    RunLogger log("/nonexistent-dir/x.csv");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.csv"), std::string::npos);
  }
}

void ExpectReadError(const std::string& text, const std::string& needle, RunLogReadOptions opt = {}) {
  const std::string path = TempPath("bad.csv");
  WriteText(path, text);
  try {
    ReadRunLog(path, opt);
    ADD_FAILURE() << "expected an error containing " << needle;
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path + needle), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

const std::string kHeader = "t,r,y,y_hat,d_hat,u1,u2,brake,solve_us,qp_status,qp_iter,late_us\n";

TEST(ReadRunLogTest, ErrorsNameTheRow) {
  ExpectReadError("", ":1: empty file");
  ExpectReadError("t,r,y,y_hat,d_hat,u2,brake,solve_us,qp_status,qp_iter,late_us\n", ":1: missing column 'u1'");
  ExpectReadError(kHeader + "0,0,0,0,0,0,0,0,0,0,0,0\n0.005,0,0,0,0,0,0,0,0,0,0\n",
                  ":3: missing column 'late_us' (the row has 11 fields");
  ExpectReadError(kHeader + "0,0,0,0,0,0,0,0,0,0,0,0\n0.005,0,nan,0,0,0,0,0,0,0,0,0\n", ":3: NaN in column 'y'");
  ExpectReadError(kHeader + "0,0,0,0,0,x1,0,0,0,0,0,0\n", ":2: column 'u1': not a number: 'x1'");
  ExpectReadError(kHeader + "0,0,0,0,0,0,0,0,0,0,0,0\n0.005,0,0,0,0,0,0,0,0,0,0,0\n0.005,0,0,0,0,0,0,0,0,0,0,0\n",
                  ":4: time t = 0.005 does not increase");
  RunLogReadOptions lenient;
  lenient.allow_missing_samples = true;
  ExpectReadError(kHeader + "0,0,0,0,0,0,nan,0,0,0,0,0\n", ":2: NaN in column 'u2'", lenient);
}

TEST(ReadRunLogTest, ColumnsInAnyOrderAndMissingSamplesWhenAllowed) {
  const std::string path = TempPath("ok.csv");
  WriteText(path, "late_us,qp_iter,qp_status,solve_us,brake,u2,u1,d_hat,y_hat,y,r,t,note\n"
                  "1,2,0,4,0.5,0.25,1.5,0,0,nan,3,0.0,a\n1,2,0,4,0.5,0.25,1.5,0,0,2.5,3,0.005,b\n");
  RunLogReadOptions opt;
  opt.allow_missing_samples = true;
  const auto rec = ReadRunLog(path, opt);
  ASSERT_EQ(rec.size(), 2U);
  EXPECT_TRUE(std::isnan(rec[0].y));
  EXPECT_EQ(rec[1].y, 2.5);
  EXPECT_EQ(rec[1].u1, 1.5);
  EXPECT_EQ(rec[1].t, 0.005);
  EXPECT_EQ(rec[1].qp_iter, 2);
  EXPECT_TRUE(std::isnan(rec[1].y_true));
  EXPECT_TRUE(std::isnan(rec[1].delay_hat));  // a log written without what the estimator learnt
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace rigmpc
