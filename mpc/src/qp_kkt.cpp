#include "rigmpc/mpc/qp_kkt.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rigmpc {

double QpKkt::max() const {
  return std::max({stationarity, primal, complementarity, dual_sign});
}

namespace {

// Violation and complementarity of one constraint lo <= v <= hi with multiplier y.
void Accumulate(double v, double lo, double hi, double y, QpKkt* kkt) {
  kkt->primal = std::max({kkt->primal, lo - v, v - hi});
  if (y > 0.0) {
    if (std::isinf(hi)) {
      kkt->dual_sign = std::max(kkt->dual_sign, y);
    } else {
      kkt->complementarity = std::max(kkt->complementarity, y * std::abs(hi - v));
    }
  } else if (y < 0.0) {
    if (std::isinf(lo)) {
      kkt->dual_sign = std::max(kkt->dual_sign, -y);
    } else {
      kkt->complementarity = std::max(kkt->complementarity, -y * std::abs(v - lo));
    }
  }
}

}  // namespace

QpKkt CheckKkt(const QpData& qp, const Eigen::VectorXd& z, const Eigen::VectorXd& multipliers) {
  const QpDims d = qp.dims();
  if (z.size() != d.n || multipliers.size() != d.constraints()) {
    throw std::invalid_argument("CheckKkt: z must have size n and multipliers size n + m");
  }
  QpKkt kkt;
  Eigen::VectorXd r = qp.H * z + qp.g + multipliers.head(d.n);
  Eigen::VectorXd az = Eigen::VectorXd::Zero(d.m_general);
  if (d.m_general > 0) {
    r += qp.A.transpose() * multipliers.tail(d.m_general);
    az = qp.A * z;
  }
  kkt.stationarity = r.lpNorm<Eigen::Infinity>();
  for (int i = 0; i < d.n; ++i) Accumulate(z(i), qp.lb(i), qp.ub(i), multipliers(i), &kkt);
  for (int j = 0; j < d.m_general; ++j) {
    Accumulate(az(j), qp.lbA(j), qp.ubA(j), multipliers(d.n + j), &kkt);
  }
  return kkt;
}

double MaxViolation(const QpData& qp, const Eigen::VectorXd& z) {
  return CheckKkt(qp, z, Eigen::VectorXd::Zero(qp.dims().constraints())).primal;
}

}  // namespace rigmpc
