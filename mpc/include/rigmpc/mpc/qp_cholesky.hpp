#pragma once
// A Cholesky factor L L' = M of a growing and shrinking symmetric positive definite matrix, with
// O(k^2) append and delete (Givens rotations). Fixed capacity, no allocation after Reserve().

#include <Eigen/Dense>

namespace rigmpc {

class UpdatableCholesky {
 public:
  /// Allocates for matrices up to capacity x capacity and empties the factor.
  void Reserve(int capacity);
  void Clear() noexcept { size_ = 0; }
  int size() const noexcept { return size_; }
  int capacity() const noexcept { return static_cast<int>(L_.rows()); }

  /// Forward substitution for the new row: l = L^-1 column (column = M(0:k, k)), and the pivot
  /// d = diagonal - l'l that an Append() of this row would take (<= 0 or tiny: dependent).
  /// `l` must have at least size() entries; only the first size() are used.
  double ComputeNewRow(const Eigen::Ref<const Eigen::VectorXd>& column, double diagonal,
                       Eigen::Ref<Eigen::VectorXd> l) const noexcept;
  /// Appends the row computed by ComputeNewRow with pivot d > 0.
  void Append(const Eigen::Ref<const Eigen::VectorXd>& l, double d) noexcept;
  /// Deletes row and column i of M.
  void Remove(int i) noexcept;

  /// x := M^-1 x (first size() entries).
  void Solve(Eigen::Ref<Eigen::VectorXd> x) const noexcept;
  /// x := L^-T x (first size() entries).
  void SolveTransposed(Eigen::Ref<Eigen::VectorXd> x) const noexcept;

 private:
  Eigen::MatrixXd L_;  // lower triangle of the leading size_ x size_ block
  int size_{0};
};

}  // namespace rigmpc
