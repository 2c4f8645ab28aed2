#pragma once
// KKT residuals of a candidate QP solution (problem and sign conventions: qp_problem.hpp).
// Backend-independent: the tests, the closed-loop checks and the bench use it on any solution.

#include <Eigen/Dense>

#include "rigmpc/mpc/qp_problem.hpp"

namespace rigmpc {

struct QpKkt {
  double stationarity{};     // || H z + g + C' y ||_inf
  double primal{};           // largest violation of lb <= z <= ub, lbA <= A z <= ubA (0 if none)
  double complementarity{};  // max_k |y_k| * (distance of c_k z to the bound y_k's sign selects)
  double dual_sign{};        // largest wrong-sign part: y_k > 0 on an infinite upper bound, etc.
  double max() const;
};

/// multipliers: size n + m (throws std::invalid_argument on size mismatch).
QpKkt CheckKkt(const QpData& qp, const Eigen::VectorXd& z, const Eigen::VectorXd& multipliers);

/// Largest constraint violation of z (0 when feasible).
double MaxViolation(const QpData& qp, const Eigen::VectorXd& z);

}  // namespace rigmpc
