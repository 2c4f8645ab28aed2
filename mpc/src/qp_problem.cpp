#include "rigmpc/mpc/qp_problem.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rigmpc {

const char* ToString(QpStatus status) noexcept {
  switch (status) {
    case QpStatus::kSolved: return "solved";
    case QpStatus::kMaxIterations: return "max_iterations";
    case QpStatus::kInfeasible: return "infeasible";
    case QpStatus::kNumericalError: return "numerical_error";
    case QpStatus::kNotSetUp: return "not_set_up";
  }
  return "unknown";
}

namespace {

std::string Size(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

void CheckVector(const Eigen::VectorXd& v, Eigen::Index size, const char* field) {
  if (v.size() != size) {
    throw std::invalid_argument(std::string("QpData.") + field + " has size " +
                                std::to_string(v.size()) + ", expected " + std::to_string(size));
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isnan(v(i))) {
      throw std::invalid_argument(std::string("QpData.") + field + "(" + std::to_string(i) +
                                  ") is NaN");
    }
  }
}

}  // namespace

void ValidateQpData(const QpData& qp) {
  const Eigen::Index n = qp.H.rows();
  if (n == 0) throw std::invalid_argument("QpData.H is empty: the QP needs n >= 1 variables");
  if (qp.H.cols() != n) {
    throw std::invalid_argument("QpData.H is " + Size(qp.H.rows(), qp.H.cols()) +
                                ", expected square");
  }
  if (!qp.H.allFinite()) throw std::invalid_argument("QpData.H has non-finite entries");
  const double asym = (qp.H - qp.H.transpose()).cwiseAbs().maxCoeff();
  if (asym > 1e-9 * (1.0 + qp.H.cwiseAbs().maxCoeff())) {
    throw std::invalid_argument("QpData.H is not symmetric (max |H - H'| = " +
                                std::to_string(asym) + ")");
  }
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (qp.H + qp.H.transpose()));
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("QpData.H is not positive definite (Cholesky failed)");
  }
  CheckVector(qp.g, n, "g");
  if (!qp.g.allFinite()) throw std::invalid_argument("QpData.g has non-finite entries");
  CheckVector(qp.lb, n, "lb");
  CheckVector(qp.ub, n, "ub");
  const Eigen::Index m = qp.A.rows();
  if (m > 0 && qp.A.cols() != n) {
    throw std::invalid_argument("QpData.A is " + Size(qp.A.rows(), qp.A.cols()) +
                                ", expected m x " + std::to_string(n));
  }
  if (!qp.A.allFinite()) throw std::invalid_argument("QpData.A has non-finite entries");
  CheckVector(qp.lbA, m, "lbA");
  CheckVector(qp.ubA, m, "ubA");
}

double QpObjective(const QpData& qp, const Eigen::VectorXd& z) {
  return 0.5 * z.dot(qp.H * z) + qp.g.dot(z);
}

}  // namespace rigmpc
