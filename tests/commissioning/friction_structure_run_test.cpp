// `rigmpc run` reports where the friction acts on the rig it ran on, as the estimator learnt it
// (docs/commissioning.md, step 5): near 0 on the calibrated emulator, whose friction is a dead band
// per drive, and high on the corner plant whose friction acts once on the shaft.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "rigmpc_process.hpp"

namespace rigmpc::test {
namespace {

double LearntShaftPercent(const std::vector<std::string>& extra) {
  std::vector<std::string> args = {"run", "--clock", "fast", "--quiet", "--config", kSource + "/config/rig.yaml"};
  args.insert(args.end(), extra.begin(), extra.end());
  const ProcessResult r = RunRigmpc(args);
  EXPECT_EQ(r.status, 0) << r.output;
  // "friction structure: 84 % on the shaft (learnt, std 3 %; plant.friction: per_drive)"
  const std::string key = "friction structure: ";
  const std::size_t at = r.output.find(key);
  const std::size_t end = at == std::string::npos ? at : r.output.find('\n', at);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no friction structure line in:\n" << r.output;
    return -1;
  }
  const std::string line = r.output.substr(at, end - at);
  EXPECT_NE(line.find(" % on the shaft (learnt, std "), std::string::npos) << line;
  EXPECT_NE(line.find("; plant.friction: per_drive)"), std::string::npos) << line;
  return std::strtod(line.c_str() + key.size(), nullptr);
}

TEST(FrictionStructureRun, TheCalibratedEmulatorIsPerDrive) {
  if (!std::filesystem::exists(RigmpcBinary())) GTEST_SKIP() << "no " << RigmpcBinary();
  EXPECT_LT(LearntShaftPercent({}), 15.0);
}

TEST(FrictionStructureRun, AShaftFrictionRigIsReportedAsSuch) {
  if (!std::filesystem::exists(RigmpcBinary())) GTEST_SKIP() << "no " << RigmpcBinary();
  EXPECT_GT(LearntShaftPercent({"--family-plant", "corner:shaft_friction_strong"}), 60.0);
}

}  // namespace
}  // namespace rigmpc::test
