// The filter design against independent derivations: the scalar closed form of the DARE, the
// Riccati difference equation iterated to convergence, and the augmented model's exact ZOH.
#include <gtest/gtest.h>

#include <cmath>

#include "estimator_test_util.hpp"
#include "rigmpc/model/riccati.hpp"

namespace rigmpc {
namespace {

// The filter Riccati recursion P+ = A P A' + W - A P C' (C P C' + V)^-1 C P A', from P = W.
Eigen::MatrixXd IterateRiccati(const KalmanDesign& k, int iterations) {
  Eigen::MatrixXd P = k.W + Eigen::MatrixXd::Identity(k.W.rows(), k.W.cols()) * 1e-6;
  for (int i = 0; i < iterations; ++i) {
    const Eigen::MatrixXd S = k.C * P * k.C.transpose() + k.V;
    P = k.A * P * k.A.transpose() + k.W -
        k.A * P * k.C.transpose() * S.ldlt().solve(k.C * P * k.A.transpose());
    P = 0.5 * (P + P.transpose()).eval();
  }
  return P;
}

// Scalar: x+ = a x + w, y = x + v. The predicted variance solves
// P = a^2 P r / (P + r) + q, i.e. P^2 + (r (1 - a^2) - q) P - q r = 0; the positive root.
TEST(KalmanDesign, ScalarClosedForm) {
  for (double a : {0.99723, 0.5, 1.0}) {
    const double q = 1e-4, r = 1e-4;
    Eigen::MatrixXd A(1, 1), C(1, 1), W(1, 1), V(1, 1);
    A << a;
    C << 1.0;
    W << q;
    V << r;
    const KalmanGain g = SteadyStateKalman(A, C, W, V);
    const double b = r * (1.0 - a * a) - q;
    const double P = 0.5 * (-b + std::sqrt(b * b + 4.0 * q * r));
    EXPECT_NEAR(g.P(0, 0), P, 1e-12 * P) << a;
    EXPECT_NEAR(g.L(0, 0), P / (P + r), 1e-12) << a;
  }
}

TEST(KalmanDesign, AugmentedModelIsTheExactZoh) {
  const PlantConfig plant = test::ShippedPlant();
  const EstimatorConfig c = test::ShippedEstimator();
  for (Region r : {Region::kPositive, Region::kNegative}) {
    const KalmanDesign k = DesignKalman(plant, c, r);
    const DiscreteScalarModel m = Discretize(CombinedModel(plant, r), plant.ts);
    ASSERT_EQ(k.A.rows(), 2);
    EXPECT_NEAR(k.A(0, 0), m.Ad, 1e-14);
    EXPECT_NEAR(k.A(0, 1), m.Bd(0), 1e-14);  // d acts like motor 1's command
    EXPECT_NEAR(k.A(1, 0), 0.0, 1e-15);
    EXPECT_NEAR(k.A(1, 1), 1.0, 1e-15);
    EXPECT_NEAR(k.Bu(0, 0), m.Bd(0), 1e-14);
    EXPECT_NEAR(k.Bu(0, 1), m.Bd(1), 1e-14);
    // With the angle: theta+ = theta + (Ad - 1) / a w + ... (the integral of the speed).
    EstimatorConfig f = c;
    f.position.enabled = true;
    const KalmanDesign k3 = DesignKalman(plant, f, r);
    const double a = CombinedModel(plant, r).a;
    EXPECT_NEAR(k3.A(0, 1), (m.Ad - 1.0) / a, 1e-12);
    EXPECT_NEAR(k3.A(0, 0), 1.0, 1e-15);
    EXPECT_NEAR((k3.A.bottomRightCorner(2, 2) - k.A).norm(), 0.0, 1e-13);
  }
  // The report's model, exact ZOH (docs/design.md): Ad = 0.99723, Bd = [0.06487, 0.05730].
  const KalmanDesign k = DesignKalman(plant, c, Region::kPositive);
  EXPECT_NEAR(k.A(0, 0), 0.99723, 1e-5);
  EXPECT_NEAR(k.Bu(0, 0), 0.06487, 1e-5);
}

TEST(KalmanDesign, SteadyStateGainMatchesTheRiccatiRecursion) {
  const PlantConfig plant = test::ShippedPlant();
  for (bool fused : {false, true}) {
    EstimatorConfig c = test::ShippedEstimator();
    c.position.enabled = fused;
    for (Region r : {Region::kPositive, Region::kNegative}) {
      const KalmanDesign k = DesignKalman(plant, c, r);
      const Eigen::MatrixXd P = IterateRiccati(k, 200000);
      EXPECT_LT((k.P - P).norm(), 1e-7 * P.norm()) << fused;
      const Eigen::MatrixXd S = k.C * P * k.C.transpose() + k.V;
      const Eigen::MatrixXd L = P * k.C.transpose() * S.inverse();
      EXPECT_LT((k.L - L).norm(), 1e-6 * L.norm()) << fused;
      // The filter's error dynamics (I - L C) A are stable.
      const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(k.A.rows(), k.A.cols());
      EXPECT_LT(((I - k.L * k.C) * k.A).eigenvalues().cwiseAbs().maxCoeff(), 1.0);
    }
  }
}

TEST(KalmanDesign, EstimatorUsesTheDesignedGain) {
  const PlantConfig plant = test::ShippedPlant();
  const EstimatorConfig c = test::ShippedEstimator();
  const SpeedEstimator est(plant, c);
  for (Region r : {Region::kPositive, Region::kNegative}) {
    const KalmanDesign k = DesignKalman(plant, c, r);
    EXPECT_DOUBLE_EQ(est.gain(r)(0), k.L(0, 0));
    EXPECT_DOUBLE_EQ(est.gain(r)(1), k.L(1, 0));
    EXPECT_DOUBLE_EQ(est.innovation_std(r), k.innovation_std(0));
  }
}

TEST(KalmanDesign, FasterDisturbanceCostsSpeedNoise) {
  // The tuning note: raising disturbance_process_std raises both gains (faster d, noisier w).
  const PlantConfig plant = test::ShippedPlant();
  EstimatorConfig slow = test::ShippedEstimator(), fast = slow;
  fast.disturbance_process_std *= 4.0;
  const KalmanDesign a = DesignKalman(plant, slow, Region::kPositive);
  const KalmanDesign b = DesignKalman(plant, fast, Region::kPositive);
  EXPECT_GT(b.L(1, 0), a.L(1, 0));
  EXPECT_GT(b.L(0, 0), a.L(0, 0));
}

}  // namespace
}  // namespace rigmpc
