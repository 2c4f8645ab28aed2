// The DARE against independent derivations: the scalar closed form and the Riccati recursion.
#include <gtest/gtest.h>

#include <cmath>

#include "rigmpc/model/riccati.hpp"

namespace rigmpc {
namespace {

// Scalar state, m inputs: P solves P = a^2 P - a^2 P^2 g / (1 + P g) + q with g = B R^-1 B',
// i.e. g P^2 + (1 - a^2 - q g) P - q = 0; the stabilizing root is the positive one.
double ScalarDare(double a, double g, double q) {
  const double b = 1.0 - a * a - q * g;
  return (-b + std::sqrt(b * b + 4.0 * g * q)) / (2.0 * g);
}

TEST(SolveDare, ScalarClosedFormTwoInputs) {
  Eigen::MatrixXd A(1, 1), B(1, 2), Q(1, 1), R = Eigen::MatrixXd::Zero(2, 2);
  A << 0.99723;
  B << 0.06487, 0.05730;
  Q << 1.0;
  R.diagonal() << 1.0, 5.0;
  const DareSolution s = SolveDare(A, B, Q, R);
  const double g = B(0) * B(0) / 1.0 + B(1) * B(1) / 5.0;
  const double P = ScalarDare(A(0), g, 1.0);
  EXPECT_NEAR(s.P(0, 0), P, 1e-10 * P);
  EXPECT_GE(s.P(0, 0), 1.0);  // P >= Q: the report's K = [-0.0368; -0.0065] cannot come from dlqr
  const double k1 = B(0) * P * A(0) / (1.0 + g * P) / 1.0;
  const double k2 = B(1) * P * A(0) / (1.0 + g * P) / 5.0;
  EXPECT_NEAR(s.K(0, 0), k1, 1e-10);
  EXPECT_NEAR(s.K(1, 0), k2, 1e-10);
}

TEST(SolveDare, MatchesRiccatiRecursion) {
  Eigen::MatrixXd A(2, 2), B(2, 2), Q(2, 2), R(2, 2);
  A << 1.0, 0.005, -0.02, 0.99;
  B << 0.06, 0.0, 0.01, 0.05;
  Q << 2.0, 0.1, 0.1, 1.0;
  R << 1.0, 0.0, 0.0, 20.0;
  const DareSolution s = SolveDare(A, B, Q, R);
  Eigen::MatrixXd P = Q;
  for (int k = 0; k < 200000; ++k) {
    const Eigen::MatrixXd K = (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
    P = A.transpose() * P * (A - B * K) + Q;
  }
  EXPECT_LT((s.P - P).norm(), 1e-8 * P.norm());
  // The residual of the equation itself.
  const Eigen::MatrixXd res = A.transpose() * s.P * A -
                              A.transpose() * s.P * B * (R + B.transpose() * s.P * B).inverse() *
                                  B.transpose() * s.P * A +
                              Q - s.P;
  EXPECT_LT(res.norm(), 1e-9 * s.P.norm());
}

TEST(SolveDare, RejectsIndefiniteR) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(1, 1), B = Eigen::MatrixXd::Ones(1, 1);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(1, 1), R = -Eigen::MatrixXd::Identity(1, 1);
  EXPECT_THROW(SolveDare(A, B, Q, R), std::invalid_argument);
}

TEST(SolveDare, UnstabilizableDoesNotConverge) {
  Eigen::MatrixXd A(1, 1), B(1, 1), Q(1, 1), R(1, 1);
  A << 1.5;
  B << 0.0;
  Q << 1.0;
  R << 1.0;
  EXPECT_THROW(SolveDare(A, B, Q, R), std::runtime_error);
}

TEST(SteadyStateKalman, ScalarClosedForm) {
  Eigen::MatrixXd A(1, 1), C(1, 1), W(1, 1), V(1, 1);
  A << 0.99;
  C << 1.0;
  W << 1e-4;
  V << 1e-2;
  const KalmanGain k = SteadyStateKalman(A, C, W, V);
  // Predicted covariance: P = a^2 P V / (P + V) + W.
  const double P = ScalarDare(0.99, 1.0 / 1e-2, 1e-4);
  EXPECT_NEAR(k.P(0, 0), P, 1e-12);
  EXPECT_NEAR(k.L(0, 0), P / (P + 1e-2), 1e-10);
}

}  // namespace
}  // namespace rigmpc
