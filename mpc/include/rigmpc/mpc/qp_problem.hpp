#pragma once
// The QP family every backend solves:
//
//   minimize 0.5 z'Hz + g'z   subject to   lb <= z <= ub   and   lbA <= A z <= ubA.
//
// H (n x n, symmetric positive definite) and A (m x n, m may be 0) are fixed at Setup; per tick
// only the vectors g, lb, ub, lbA, ubA change. Missing bounds are +-infinity; lb == ub (or
// lbA == ubA) makes an equality.
//
// Constraint numbering, shared by every backend (multipliers, active sets): constraint k < n is the
// bound on z_k, constraint n + j is general row j. Multipliers y (size n + m) follow
//   H z + g + C' y = 0,   C = [I; A],
// so y_k >= 0 when the upper side of k is active, y_k <= 0 when the lower side is, 0 when inactive.

#include <Eigen/Dense>

#include <cstdint>

namespace rigmpc {

struct QpDims {
  int n{};          // variables
  int m_general{};  // general rows (A's rows)
  int constraints() const { return n + m_general; }
};

struct QpData {
  Eigen::MatrixXd H;  // n x n, SPD
  Eigen::VectorXd g;  // n
  Eigen::VectorXd lb, ub;  // n
  Eigen::MatrixXd A;       // m x n (m = 0: A may be 0 x n or empty)
  Eigen::VectorXd lbA, ubA;  // m
  /// Optional layout hint: z is stage-major with this many variables per stage (0: no layout).
  /// Results never depend on it; the dense solver uses it for its saturation test.
  int stage_vars{0};

  QpDims dims() const { return {static_cast<int>(H.rows()), static_cast<int>(A.rows())}; }
};

enum class QpStatus : std::int8_t {
  kSolved,          // KKT point to the solver's tolerances
  kMaxIterations,   // iteration cap hit: the solution is the best feasible iterate (see backend)
  kInfeasible,      // the constraints admit no point (lb > ub, lbA > ubA, or detected)
  kNumericalError,  // non-finite data or a numerical breakdown: the solution is a safe fallback
  kNotSetUp,        // Solve() before a successful Setup()
};

const char* ToString(QpStatus status) noexcept;

/// Which side of a constraint is in an active (working) set.
enum class ActiveSide : std::int8_t { kLower = -1, kInactive = 0, kUpper = 1 };

/// Throws std::invalid_argument with a message naming the offending field when the sizes disagree,
/// H is not symmetric or not positive definite, or H, A hold non-finite entries.
/// Vectors may hold +-infinity (no bound) but not NaN.
void ValidateQpData(const QpData& qp);

/// 0.5 z'Hz + g'z.
double QpObjective(const QpData& qp, const Eigen::VectorXd& z);

}  // namespace rigmpc
