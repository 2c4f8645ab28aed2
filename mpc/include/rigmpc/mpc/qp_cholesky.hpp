#pragma once
// A Cholesky factor L L' = M of a growing and shrinking symmetric positive definite matrix, with
// O(k^2) append and delete (Givens rotations). Fixed capacity, no allocation after Reserve().
//
// Layout: L row-major with a row stride padded to a multiple of 4 doubles (one AVX register), so
// that the forward substitution is a dot product over a contiguous row, the back substitution an
// axpy with a contiguous row, an append writes one contiguous row and a delete moves rows and
// rotates each row's adjacent column pair in one pass over the rows. No Eigen triangular kernels:
// they are blocked for large matrices and cost several times the arithmetic at k <= 400.

#include <Eigen/Dense>

#include <vector>

namespace rigmpc {

class UpdatableCholesky {
 public:
  /// Allocates for matrices up to capacity x capacity and empties the factor.
  void Reserve(int capacity);
  void Clear() noexcept { size_ = 0; }
  int size() const noexcept { return size_; }
  int capacity() const noexcept { return capacity_; }

  /// Forward substitution for the new row: l = L^-1 column (column = M(0:k, k)), and the pivot
  /// d = diagonal - l'l that an Append() of this row would take (<= 0 or tiny: dependent).
  /// `l` must have at least size() entries; only the first size() are used.
  double ComputeNewRow(const Eigen::Ref<const Eigen::VectorXd>& column, double diagonal,
                       Eigen::Ref<Eigen::VectorXd> l) const noexcept;
  /// Appends the row computed by ComputeNewRow with pivot d > 0.
  void Append(const Eigen::Ref<const Eigen::VectorXd>& l, double d) noexcept;
  /// Appends b rows at once: C (size() x b, row-major) holds M(0:k, new), S (b x b, row-major,
  /// lower triangle read, overwritten) M(new, new). Blocked: X = L^-1 C by forward substitutions,
  /// then a right-looking factorization of S - X'X (rank-one updates of contiguous rows), so the
  /// dependency chain is k + b steps instead of about b (k + b / 2) for b single appends. Stops at
  /// the first pivot d <= dependent_tolerance * diagonal and returns the number of rows appended
  /// (the first ones, in order). With u != nullptr, extends u = L^-1 r by the new rows' entries
  /// given their right-hand sides r_new (size b).
  int AppendBlock(const double* C, double* S, int b, double dependent_tolerance, double* u,
                  const double* r_new) noexcept;
  /// Deletes row and column i of M.
  void Remove(int i) noexcept { Remove(i, nullptr); }
  /// Deletes row and column i of M and keeps u = L^-1 r consistent: on entry u = L^-1 r, on exit
  /// u (first size() entries) = L'^-1 r' with r' = r without entry i. O(k) on top of the delete.
  void Remove(int i, double* u) noexcept;

  /// x := M^-1 x (first size() entries).
  void Solve(Eigen::Ref<Eigen::VectorXd> x) const noexcept;
  /// x := L^-1 x (first size() entries).
  void SolveForward(Eigen::Ref<Eigen::VectorXd> x) const noexcept { Forward(x.data()); }
  /// x := L^-T x (first size() entries).
  void SolveTransposed(Eigen::Ref<Eigen::VectorXd> x) const noexcept { Backward(x.data()); }
  /// Row i of L (its first i + 1 entries are L(i, 0..i)); Row(size() - 1) after an Append() extends u = L^-1 r.
  const double* Row(int i) const noexcept { return a_.data() + static_cast<std::size_t>(i) * stride_; }
  double Diagonal(int i) const noexcept { return Row(i)[i]; }

 private:
  void Forward(double* x) const noexcept;
  void ForwardPair(double* x, double* y) const noexcept;  // Forward(x), Forward(y) in one pass
  void Backward(double* x) const noexcept;
  double* RowPtr(int i) noexcept { return a_.data() + static_cast<std::size_t>(i) * stride_; }

  std::vector<double> a_;  // row i at a_[i * stride_], entries 0..i valid
  std::vector<double> c_, s_;  // rotations of a delete
  std::vector<double> x_;      // AppendBlock: X = L^-1 C, then the new rows' right-hand sides
  std::vector<double> diag_;   // AppendBlock: the diagonal of S before the updates
  std::vector<double> inv_;    // 1 / L_ii (substitutions multiply)
  int capacity_{0};
  std::size_t stride_{0};
  int size_{0};
};

}  // namespace rigmpc
