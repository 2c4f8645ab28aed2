#include "rigmpc/mpc/qp_cholesky.hpp"

#include <cmath>

namespace rigmpc {

void UpdatableCholesky::Reserve(int capacity) {
  L_.setZero(capacity, capacity);
  size_ = 0;
}

double UpdatableCholesky::ComputeNewRow(const Eigen::Ref<const Eigen::VectorXd>& column,
                                        double diagonal,
                                        Eigen::Ref<Eigen::VectorXd> l) const noexcept {
  const int k = size_;
  if (k == 0) return diagonal;
  l.head(k) = column.head(k);
  L_.topLeftCorner(k, k).triangularView<Eigen::Lower>().solveInPlace(l.head(k));
  return diagonal - l.head(k).squaredNorm();
}

void UpdatableCholesky::Append(const Eigen::Ref<const Eigen::VectorXd>& l, double d) noexcept {
  const int k = size_;
  L_.row(k).head(k) = l.head(k).transpose();
  L_(k, k) = std::sqrt(d);
  ++size_;
}

void UpdatableCholesky::Remove(int i) noexcept {
  const int k = size_;
  // Drop row i: rows below move up, leaving a lower Hessenberg trailing block.
  for (int r = i; r + 1 < k; ++r) L_.row(r).head(r + 2) = L_.row(r + 1).head(r + 2);
  // Rotate column pairs (j, j+1) from the right to zero the superdiagonal; L G G' L' = M.
  for (int j = i; j + 1 < k; ++j) {
    const double a = L_(j, j);
    const double b = L_(j, j + 1);
    const double r = std::hypot(a, b);
    const double c = a / r;
    const double s = b / r;
    for (int q = j; q + 1 < k; ++q) {
      const double x = L_(q, j);
      const double y = L_(q, j + 1);
      L_(q, j) = c * x + s * y;
      L_(q, j + 1) = -s * x + c * y;
    }
    L_(j, j + 1) = 0.0;
  }
  L_.row(k - 1).head(k).setZero();
  L_.col(k - 1).head(k).setZero();
  --size_;
}

void UpdatableCholesky::Solve(Eigen::Ref<Eigen::VectorXd> x) const noexcept {
  const int k = size_;
  if (k == 0) return;
  const auto L = L_.topLeftCorner(k, k);
  L.triangularView<Eigen::Lower>().solveInPlace(x.head(k));
  L.transpose().triangularView<Eigen::Upper>().solveInPlace(x.head(k));
}

void UpdatableCholesky::SolveTransposed(Eigen::Ref<Eigen::VectorXd> x) const noexcept {
  const int k = size_;
  if (k == 0) return;
  L_.topLeftCorner(k, k).transpose().triangularView<Eigen::Upper>().solveInPlace(x.head(k));
}

}  // namespace rigmpc
