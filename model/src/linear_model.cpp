#include "rigmpc/model/linear_model.hpp"

#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace rigmpc {

ScalarModel CombinedModel(const FirstOrderModel& m1, const FirstOrderModel& m2) {
  ScalarModel m;
  m.a = -(m1.tau + m2.tau) / (2.0 * m1.tau * m2.tau);
  m.B << m1.A0 / m1.tau, m2.A0 / m2.tau;
  return m;
}

ScalarModel CombinedModel(const PlantConfig& plant, Region region) {
  return CombinedModel(plant.motors[0].model(region), plant.motors[1].model(region));
}

PerMotorModel PerMotorStateSpace(const FirstOrderModel& m1, const FirstOrderModel& m2) {
  PerMotorModel m;
  m.A.diagonal() << -1.0 / m1.tau, -1.0 / m2.tau;
  m.B.diagonal() << m1.A0 / m1.tau, m2.A0 / m2.tau;
  return m;
}

std::pair<Eigen::MatrixXd, Eigen::MatrixXd> DiscretizeZoh(const Eigen::MatrixXd& A,
                                                          const Eigen::MatrixXd& B, double ts) {
  if (A.rows() != A.cols() || B.rows() != A.rows())
    throw std::invalid_argument("DiscretizeZoh: A must be square and B must have A's rows");
  if (!(ts > 0)) throw std::invalid_argument("DiscretizeZoh: ts must be > 0");
  const Eigen::Index n = A.rows(), m = B.cols();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * ts;
  M.topRightCorner(n, m) = B * ts;
  const Eigen::MatrixXd E = M.exp();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

DiscreteScalarModel Discretize(const ScalarModel& model, double ts) {
  Eigen::MatrixXd A(1, 1);
  A(0, 0) = model.a;
  const auto [Ad, Bd] = DiscretizeZoh(A, model.B, ts);
  DiscreteScalarModel d;
  d.Ad = Ad(0, 0);
  d.Bd = Bd.row(0);
  d.ts = ts;
  return d;
}

}  // namespace rigmpc
