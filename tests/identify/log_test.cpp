// The CSV log reader of identification: good logs, and bad ones whose errors name the row or path.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "identify_helpers.hpp"
#include "rigmpc/model/identify_log.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc::test {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

std::string ErrorOf(const std::string& text) {
  std::istringstream in(text);
  try {
    ParseIdentLog(in, "log.csv");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(IdentLogReader, ReadsColumnsInAnyOrderAndIgnoresOthers) {
  std::istringstream in("t,r,y,y_hat,u1,u2,brake\n0,1,0.5,0.4,1.2,0,0\n0.005,1,0.6,0.5,1.2,0.1,0\n\n");
  const IdentLog log = ParseIdentLog(in, "run.csv");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_DOUBLE_EQ(log.t[1], 0.005);
  EXPECT_DOUBLE_EQ(log.y[1], 0.6);
  EXPECT_DOUBLE_EQ(log.u1[0], 1.2);
  EXPECT_DOUBLE_EQ(log.u2[1], 0.1);
}

TEST(IdentLogReader, ARunLogsTicksWithoutASampleAreSkipped) {
  // sample_status 1 (missing) and a fresh sample the supervisor refused (y NaN): no data there.
  std::istringstream in("t,y,u1,u2,sample_status\n0,0.5,1.2,0,0\n0.005,nan,1.2,0,1\n0.01,nan,1.2,0,0\n"
                        "0.015,0.6,1.3,0,0\n");
  const IdentLog log = ParseIdentLog(in, "run.csv");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_DOUBLE_EQ(log.t[1], 0.015);
  EXPECT_DOUBLE_EQ(log.u1[1], 1.3);
}

TEST(IdentLogReader, MissingColumnNamesTheColumn) {
  EXPECT_THAT(ErrorOf("t,u1,y\n0,1,2\n"), StartsWith("log.csv:1: missing column 'u2'"));
  EXPECT_THAT(ErrorOf("\n\ntime,u1,u2,y\n0,1,2,3\n"), StartsWith("log.csv:3: missing column 't'"));
  EXPECT_THAT(ErrorOf(""), StartsWith("log.csv: empty log"));
  EXPECT_THAT(ErrorOf("t,u1,u2,y\n"), StartsWith("log.csv: no data rows"));
}

TEST(IdentLogReader, NanRowNamesTheRow) {
  EXPECT_THAT(ErrorOf("t,u1,u2,y\n0,1,0,2\n0.005,1,0,nan\n"),
              StartsWith("log.csv:3: row 2: y: not a finite number: 'nan'"));
  EXPECT_THAT(ErrorOf("t,u1,u2,y\n0,1,0,2\n0.005,inf,0,2\n"), StartsWith("log.csv:3: row 2: u1: not a finite number"));
  EXPECT_THAT(ErrorOf("t,u1,u2,y\n0,1,0,2\n0.005,1,,2\n"), StartsWith("log.csv:3: row 2: u2: not a number: ''"));
  EXPECT_THAT(ErrorOf("t,u1,u2,y\n0,1,0,2\n\n0.005,1,0,2.0V\n"),
              StartsWith("log.csv:4: row 2: y: not a number: '2.0V'"));
  EXPECT_THAT(ErrorOf("t,u1,u2,y\n0,1,0\n"), StartsWith("log.csv:2: row 1: expected 4 fields, got 3"));
}

TEST(IdentLogReader, TimeThatDoesNotIncreaseNamesTheRow) {
  EXPECT_THAT(ErrorOf("t,u1,u2,y\n0,1,0,2\n0.005,1,0,2\n0.005,1,0,2\n"),
              StartsWith("log.csv:4: row 3: t: time does not increase (0.005 after 0.005)"));
  EXPECT_THAT(ErrorOf("t,u1,u2,y\n1,1,0,2\n0.5,1,0,2\n"), StartsWith("log.csv:3: row 2: t: time does not increase"));
}

TEST(IdentLogReader, MissingPathAndDirectoryNameThePath) {
  const std::string missing = std::string(RIGMPC_BINARY_DIR) + "/no/such/log.csv";
  try {
    LoadIdentLog(missing);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": no such file");
  }
  const std::string dir = std::string(RIGMPC_BINARY_DIR);
  try {
    LoadIdentLog(dir);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), dir + ": is a directory, expected a CSV log");
  }
}

TEST(IdentLogReader, RoundTripOfAnEmulatorExperimentGivesTheSameModel) {
  IdentLog log;
  const IdentifiedStep direct = RunOnEmulator(RepoEmulatorConfig(), ReportStepExperiments()[0], 0.005, &log);
  const std::string path = std::string(RIGMPC_BINARY_DIR) + "/identify_roundtrip_G1p.csv";
  WriteIdentLog(log, path);
  const auto steps = IdentifySteps(LoadIdentLog(path));
  std::filesystem::remove(path);
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_EQ(steps[0].model.name, "G1+");
  EXPECT_NEAR(steps[0].model.A0, direct.model.A0, 1e-6 * direct.model.A0);
  EXPECT_NEAR(steps[0].model.tau, direct.model.tau, 1e-6 * direct.model.tau);
  EXPECT_NEAR(steps[0].model.op_speed, direct.model.op_speed, 1e-6);
  EXPECT_DOUBLE_EQ(steps[0].model.op_command, 1.13);
}

}  // namespace
}  // namespace rigmpc::test
