#pragma once
// State-space forms of the identified models (report, section 3) and their exact discretization.

#include <Eigen/Dense>

#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {

/// The combined single-state model, eq. 3.9: x' = a x + B u, y = x, u = [u1, u2] (speed V, command V).
struct ScalarModel {
  double a{};
  Eigen::RowVector2d B{Eigen::RowVector2d::Zero()};
};

/// Its exact zero-order-hold discretization: x[k+1] = Ad x[k] + Bd u[k].
struct DiscreteScalarModel {
  double Ad{};
  Eigen::RowVector2d Bd{Eigen::RowVector2d::Zero()};
  double ts{};
  /// Static gain of each input, Bd / (1 - Ad) [speed V per command V].
  double StaticGain(int input) const { return Bd(input) / (1.0 - Ad); }
};

/// The per-motor state space, eq. 3.8: x = [y1, y2] (each motor's contribution), y = y1 + y2.
struct PerMotorModel {
  Eigen::Matrix2d A{Eigen::Matrix2d::Zero()};
  Eigen::Matrix2d B{Eigen::Matrix2d::Zero()};
  Eigen::RowVector2d C{1.0, 1.0};
};

/// eq. 3.9: a = -(tau1 + tau2) / (2 tau1 tau2), B = [A01/tau1, A02/tau2].
ScalarModel CombinedModel(const FirstOrderModel& motor1, const FirstOrderModel& motor2);
/// The combined model of a region of the gain schedule.
ScalarModel CombinedModel(const PlantConfig& plant, Region region);
/// eq. 3.8.
PerMotorModel PerMotorStateSpace(const FirstOrderModel& motor1, const FirstOrderModel& motor2);

/// Exact ZOH of x' = A x + B u over ts: the matrix exponential of [[A, B], [0, 0]] ts.
/// Returns (Ad, Bd). Throws std::invalid_argument on mismatched sizes or ts <= 0.
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> DiscretizeZoh(const Eigen::MatrixXd& A,
                                                          const Eigen::MatrixXd& B, double ts);
DiscreteScalarModel Discretize(const ScalarModel& model, double ts);

}  // namespace rigmpc
