#include "rigmpc/mpc/qp_cholesky.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace rigmpc {

namespace {

// Contiguous dot product (Eigen's vectorized reduction; a plain loop does not vectorize without
// reassociation).
inline double Dot(const double* a, const double* b, int k) noexcept {
  if (k <= 0) return 0.0;
  return Eigen::Map<const Eigen::VectorXd>(a, k).dot(Eigen::Map<const Eigen::VectorXd>(b, k));
}

}  // namespace

void UpdatableCholesky::Reserve(int capacity) {
  capacity_ = capacity;
  stride_ = static_cast<std::size_t>((capacity + 3) / 4 * 4);
  a_.assign(stride_ * static_cast<std::size_t>(capacity) + 4, 0.0);
  c_.assign(static_cast<std::size_t>(capacity) + 1, 0.0);
  s_.assign(static_cast<std::size_t>(capacity) + 1, 0.0);
  x_.assign(static_cast<std::size_t>(capacity) * static_cast<std::size_t>(capacity) + static_cast<std::size_t>(capacity) + 4, 0.0);
  diag_.assign(static_cast<std::size_t>(capacity) + 1, 0.0);
  inv_.assign(static_cast<std::size_t>(capacity) + 1, 0.0);
  size_ = 0;
}

void UpdatableCholesky::Forward(double* x) const noexcept {
  for (int i = 0; i < size_; ++i) {
    const double* r = Row(i);
    x[i] = (x[i] - Dot(r, x, i)) * inv_[static_cast<std::size_t>(i)];
  }
}

void UpdatableCholesky::Backward(double* x) const noexcept {
  // L' x = y by columns of L' = rows of L: x_j = y_j / L_jj, then y_0..j-1 -= x_j L(j, 0..j-1).
  for (int j = size_ - 1; j >= 0; --j) {
    const double* r = Row(j);
    const double xj = x[j] * inv_[static_cast<std::size_t>(j)];
    x[j] = xj;
    for (int i = 0; i < j; ++i) x[i] -= xj * r[i];
  }
}

double UpdatableCholesky::ComputeNewRow(const Eigen::Ref<const Eigen::VectorXd>& column,
                                        double diagonal,
                                        Eigen::Ref<Eigen::VectorXd> l) const noexcept {
  const int k = size_;
  if (k == 0) return diagonal;
  double* x = l.data();
  const double* c = column.data();
  if (x != c) std::memcpy(x, c, sizeof(double) * static_cast<std::size_t>(k));
  Forward(x);
  return diagonal - Dot(x, x, k);
}

void UpdatableCholesky::Append(const Eigen::Ref<const Eigen::VectorXd>& l, double d) noexcept {
  const int k = size_;
  double* r = RowPtr(k);
  if (k > 0) std::memcpy(r, l.data(), sizeof(double) * static_cast<std::size_t>(k));
  r[k] = std::sqrt(d);
  inv_[static_cast<std::size_t>(k)] = 1.0 / r[k];
  ++size_;
}

int UpdatableCholesky::AppendBlock(const double* C, double* S, int b, double dependent_tolerance, double* u,
                                   const double* r_new) noexcept {
  const int k = size_;
  b = std::min(b, capacity_ - k);
  if (b <= 0) return 0;
  const auto B = static_cast<std::size_t>(b);
  double* X = x_.data();
  // X = L^-1 C with each column X_j contiguous (stride K), by forward substitution in dot-product
  // form: x_ij = (c_ij - L_i,0:i X_j,0:i) / L_ii, the accumulation in registers. (The row-wise
  // axpy form chained every update of a b-wide row through memory: store-forwarding stalls.)
  const auto K = static_cast<std::size_t>(std::max(k, 1));
  for (int j = 0; j < b; ++j) {
    double* xj = X + static_cast<std::size_t>(j) * K;
    for (int i = 0; i < k; ++i) xj[i] = C[static_cast<std::size_t>(i) * B + static_cast<std::size_t>(j)];
  }
  for (int i = 0; i < k; ++i) {
    const double* li = Row(i);
    const double inv = inv_[static_cast<std::size_t>(i)];
    for (int j = 0; j < b; ++j) {
      double* xj = X + static_cast<std::size_t>(j) * K;
      xj[i] = (xj[i] - Dot(li, xj, i)) * inv;
    }
  }
  // S := S - X'X (lower triangle, row j over columns 0..j).
  for (int j = 0; j < b; ++j) diag_[static_cast<std::size_t>(j)] = S[static_cast<std::size_t>(j) * B + static_cast<std::size_t>(j)];
  for (int j = 0; j < b; ++j) {
    const double* xj = X + static_cast<std::size_t>(j) * K;
    double* sj = S + static_cast<std::size_t>(j) * B;
    for (int q = 0; q <= j; ++q) sj[q] -= Dot(xj, X + static_cast<std::size_t>(q) * K, k);
  }
  // Right-looking factorization on the upper triangle U (row-major; U(l, j) = S[j][l] read from
  // the lower triangle once): S_new = U'U. Copy the lower triangle into the upper first.
  for (int j = 0; j < b; ++j)
    for (int q = 0; q < j; ++q) S[static_cast<std::size_t>(q) * B + static_cast<std::size_t>(j)] = S[static_cast<std::size_t>(j) * B + static_cast<std::size_t>(q)];
  int done = 0;
  for (int l = 0; l < b; ++l) {
    double* ul = S + static_cast<std::size_t>(l) * B;
    const double d = ul[l];
    if (!(d > dependent_tolerance * diag_[static_cast<std::size_t>(l)])) break;
    const double p = std::sqrt(d);
    ul[l] = p;
    const double inv = 1.0 / p;
    for (int q = l + 1; q < b; ++q) ul[q] *= inv;
    for (int j = l + 1; j < b; ++j) {
      const double a = ul[j];
      double* uj = S + static_cast<std::size_t>(j) * B;
      for (int q = j; q < b; ++q) uj[q] -= a * ul[q];
    }
    done = l + 1;
  }
  // The new rows of L: row k + j = [X(:, j)', U(0..j, j)'].
  for (int j = 0; j < done; ++j) {
    double* r = RowPtr(k + j);
    if (k > 0) std::memcpy(r, X + static_cast<std::size_t>(j) * K, sizeof(double) * static_cast<std::size_t>(k));
    for (int l = 0; l <= j; ++l) r[k + l] = S[static_cast<std::size_t>(l) * B + static_cast<std::size_t>(j)];
    inv_[static_cast<std::size_t>(k + j)] = 1.0 / r[k + j];
  }
  if (u != nullptr && done > 0) {
    // u_new = U'^-1 (r_new - X'u_old).
    double* t = u + k;
    for (int j = 0; j < done; ++j) t[j] = r_new[j] - Dot(u, X + static_cast<std::size_t>(j) * K, k);
    for (int l = 0; l < done; ++l) {
      const double* ul = S + static_cast<std::size_t>(l) * B;
      const double y = t[l] / ul[l];
      t[l] = y;
      for (int q = l + 1; q < done; ++q) t[q] -= y * ul[q];
    }
  }
  size_ = k + done;
  return done;
}

void UpdatableCholesky::Remove(int i, double* u) noexcept {
  const int k = size_;
  if (i < 0 || i >= k) return;
  // Drop row i: rows below move up (row r then has entries 0..r+1, a lower Hessenberg block).
  // Rotations of column pairs (j, j+1), j = i..k-2, from the right zero the superdiagonal
  // (L G G' L' = M). Column pair by column pair: rotation j comes from row j (which has taken
  // rotations i..j-1 already) and is applied to the rows below it, which are independent of one
  // another (a chain of rotations along one row would wait on each rotation's result).
  for (int q = i; q + 1 < k; ++q)
    std::memcpy(RowPtr(q), Row(q + 1), sizeof(double) * static_cast<std::size_t>(q + 2));
  double* base = a_.data();
  for (int j = i; j + 1 < k; ++j) {
    double* rj = base + static_cast<std::size_t>(j) * stride_;
    const double a = rj[j], b = rj[j + 1];
    const double h = std::sqrt(a * a + b * b);  // entries of a Cholesky factor: no overflow
    const double c = a / h, s = b / h;
    c_[j] = c;
    s_[j] = s;
    rj[j] = h;
    rj[j + 1] = 0.0;
    inv_[static_cast<std::size_t>(j)] = 1.0 / h;
    double* x = rj + stride_ + j;  // row j + 1, column j
    for (int q = j + 1; q + 1 < k; ++q, x += stride_) {
      const double x0 = x[0], x1 = x[1];
      x[0] = c * x0 + s * x1;
      x[1] = -s * x0 + c * x1;
    }
  }
  if (u != nullptr) {
    // r' = (L without row i) u = L' G' u: u' = the first k - 1 entries of G' u.
    for (int j = i; j + 1 < k; ++j) {
      const double x = u[j], y = u[j + 1];
      u[j] = c_[j] * x + s_[j] * y;
      u[j + 1] = -s_[j] * x + c_[j] * y;
    }
  }
  --size_;
}

void UpdatableCholesky::Solve(Eigen::Ref<Eigen::VectorXd> x) const noexcept {
  if (size_ == 0) return;
  Forward(x.data());
  Backward(x.data());
}

}  // namespace rigmpc
