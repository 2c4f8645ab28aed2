#pragma once
// The input box of one stage's decision variables, shared by the condensed and the sparse form:
// v1 at k, then v2 at k + 1, or v2 split into its positive and negative parts at k + 1 and k + 2
// (the L1 penalty on motor 2).

#include <Eigen/Dense>
#include <array>

namespace rigmpc {

inline void WriteStageInputBounds(Eigen::VectorXd& lb, Eigen::VectorXd& ub, int k, bool split_v2,
                                  const std::array<double, 2>& lo, const std::array<double, 2>& hi) noexcept {
  lb(k) = lo[0];
  ub(k) = hi[0];
  if (split_v2) {
    lb(k + 1) = 0.0;
    ub(k + 1) = hi[1];
    lb(k + 2) = 0.0;
    ub(k + 2) = -lo[1];
  } else {
    lb(k + 1) = lo[1];
    ub(k + 1) = hi[1];
  }
}

}  // namespace rigmpc
