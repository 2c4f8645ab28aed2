// The MPC's input box follows the estimator's friction structure (model/friction.hpp): per drive
// the effective range is the drive map's, on the shaft the command range itself; both QP forms,
// every stage, and only through the controller's ControlInput.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rigmpc/control/mpc_controller.hpp"
#include "rigmpc/model/friction.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc {
namespace {

void ExpectBoxOnEveryStage(const MpcForm& form, double lo1, double hi1) {
  const int n = form.horizon();
  for (Region r : {Region::kPositive, Region::kNegative}) {
    const Eigen::VectorXd& lb = form.is_sparse() ? form.sparse()->qp(r).lb : form.condensed()->qp(r).lb;
    const Eigen::VectorXd& ub = form.is_sparse() ? form.sparse()->qp(r).ub : form.condensed()->qp(r).ub;
    const int stride = form.is_sparse() ? form.sparse()->stage_vars() : form.condensed()->stage_vars();
    for (int j = 0; j < n; ++j) {
      const int k = j * stride;  // v1 first in each stage of either form
      EXPECT_DOUBLE_EQ(lb(k), lo1) << j;
      EXPECT_DOUBLE_EQ(ub(k), hi1) << j;
    }
  }
}

TEST(MpcInputRange, FollowsTheLearntShaftFraction) {
  const RigConfigFile rig = LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml");
  for (const char* backend : {"dense", "sparse"}) {
    MpcConfig c = ParseMpcConfig(rig.root["mpc"]);
    c.backend = backend;
    if (c.backend == std::string("sparse")) c.formulation = MpcFormulation::kSparse;
    MpcController mpc(rig.plant, c);
    FrictionModel friction(rig.plant, c.friction_smoothing);
    const double per_drive_hi = friction.Effective(0, 2.5);
    const double per_drive_lo = friction.Effective(0, -2.5);
    ExpectBoxOnEveryStage(mpc.mpc(), per_drive_lo, per_drive_hi);
    std::vector<double> preview(static_cast<std::size_t>(mpc.preview_length()), 3.0);
    ControlInput in;
    in.y_hat = in.y = 3.0;
    in.r = 3.0;
    in.preview = preview;
    in.shaft_fraction = 1.0;
    mpc.Reset(3.0);
    mpc.Compute(in);
    ExpectBoxOnEveryStage(mpc.mpc(), -2.5, 2.5);
    in.shaft_fraction = 0.5;
    mpc.Compute(in);
    ExpectBoxOnEveryStage(mpc.mpc(), 0.5 * per_drive_lo - 1.25, 0.5 * per_drive_hi + 1.25);
  }
}

}  // namespace
}  // namespace rigmpc
