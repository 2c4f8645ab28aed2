#pragma once
// The discrete algebraic Riccati equation, P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q, solved by the
// structured doubling algorithm (Chu, Fan, Lin 2005), which converges quadratically. Setup-time only.

#include <Eigen/Dense>

namespace rigmpc {

struct DareSolution {
  Eigen::MatrixXd P;   // stabilizing solution
  Eigen::MatrixXd K;   // gain, u = -K x: K = (R + B'PB)^-1 B'PA
  int iterations{};
};

/// Throws std::invalid_argument on bad sizes or an R that is not positive definite, and
/// std::runtime_error when the doubling does not converge (e.g. (A, B) not stabilizable).
DareSolution SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                       const Eigen::MatrixXd& R);

/// The steady-state Kalman gain for x+ = A x + w, y = C x + v, cov(w) = W, cov(v) = V, through the
/// dual DARE. Returns the predicted covariance P and the gain L = P C' (C P C' + V)^-1
/// (the measurement update x^ = x- + L (y - C x-)).
struct KalmanGain {
  Eigen::MatrixXd P;
  Eigen::MatrixXd L;
};
KalmanGain SteadyStateKalman(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, const Eigen::MatrixXd& W,
                             const Eigen::MatrixXd& V);

}  // namespace rigmpc
