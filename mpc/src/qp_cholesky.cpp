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
  // Four rows per step: their dot products with the solved prefix x(0:i) in one pass (four
  // independent accumulations), then the 4 x 4 triangle. One row at a time chained each row's
  // reduction and loop exit on the previous row's result.
  const int k = size_;
  int i = 0;
  for (; i + 4 <= k; i += 4) {
    const double* r0 = Row(i);
    const double* r1 = Row(i + 1);
    const double* r2 = Row(i + 2);
    const double* r3 = Row(i + 3);
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
#pragma omp simd reduction(+ : s0, s1, s2, s3)
    for (int p = 0; p < i; ++p) {
      s0 += r0[p] * x[p];
      s1 += r1[p] * x[p];
      s2 += r2[p] * x[p];
      s3 += r3[p] * x[p];
    }
    const auto u = static_cast<std::size_t>(i);
    const double x0 = (x[i] - s0) * inv_[u];
    const double x1 = (x[i + 1] - s1 - r1[i] * x0) * inv_[u + 1];
    const double x2 = (x[i + 2] - s2 - r2[i] * x0 - r2[i + 1] * x1) * inv_[u + 2];
    const double x3 = (x[i + 3] - s3 - r3[i] * x0 - r3[i + 1] * x1 - r3[i + 2] * x2) * inv_[u + 3];
    x[i] = x0;
    x[i + 1] = x1;
    x[i + 2] = x2;
    x[i + 3] = x3;
  }
  for (; i < k; ++i) x[i] = (x[i] - Dot(Row(i), x, i)) * inv_[static_cast<std::size_t>(i)];
}

void UpdatableCholesky::ForwardPair(double* x, double* y) const noexcept {
  // Forward() on two right-hand sides at once: each row of L loaded once, eight accumulations.
  const int k = size_;
  int i = 0;
  for (; i + 4 <= k; i += 4) {
    const double* r0 = Row(i);
    const double* r1 = Row(i + 1);
    const double* r2 = Row(i + 2);
    const double* r3 = Row(i + 3);
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, t0 = 0.0, t1 = 0.0, t2 = 0.0, t3 = 0.0;
#pragma omp simd reduction(+ : s0, s1, s2, s3, t0, t1, t2, t3)
    for (int p = 0; p < i; ++p) {
      s0 += r0[p] * x[p];
      s1 += r1[p] * x[p];
      s2 += r2[p] * x[p];
      s3 += r3[p] * x[p];
      t0 += r0[p] * y[p];
      t1 += r1[p] * y[p];
      t2 += r2[p] * y[p];
      t3 += r3[p] * y[p];
    }
    const auto u = static_cast<std::size_t>(i);
    const double x0 = (x[i] - s0) * inv_[u];
    const double y0 = (y[i] - t0) * inv_[u];
    const double x1 = (x[i + 1] - s1 - r1[i] * x0) * inv_[u + 1];
    const double y1 = (y[i + 1] - t1 - r1[i] * y0) * inv_[u + 1];
    const double x2 = (x[i + 2] - s2 - r2[i] * x0 - r2[i + 1] * x1) * inv_[u + 2];
    const double y2 = (y[i + 2] - t2 - r2[i] * y0 - r2[i + 1] * y1) * inv_[u + 2];
    const double x3 = (x[i + 3] - s3 - r3[i] * x0 - r3[i + 1] * x1 - r3[i + 2] * x2) * inv_[u + 3];
    const double y3 = (y[i + 3] - t3 - r3[i] * y0 - r3[i + 1] * y1 - r3[i + 2] * y2) * inv_[u + 3];
    x[i] = x0;
    x[i + 1] = x1;
    x[i + 2] = x2;
    x[i + 3] = x3;
    y[i] = y0;
    y[i + 1] = y1;
    y[i + 2] = y2;
    y[i + 3] = y3;
  }
  for (; i < k; ++i) {
    const double* r = Row(i);
    x[i] = (x[i] - Dot(r, x, i)) * inv_[static_cast<std::size_t>(i)];
    y[i] = (y[i] - Dot(r, y, i)) * inv_[static_cast<std::size_t>(i)];
  }
}

void UpdatableCholesky::Backward(double* x) const noexcept {
  // L' x = y by columns of L' = rows of L, four at a time from the bottom: the 4 x 4 triangle of
  // rows j-4..j-1, then y(0:j-4) -= their rows times their x in one pass (one row at a time made
  // a pass per row, each reading the entry the previous pass had just stored).
  int j = size_;
  for (; j >= 4; j -= 4) {
    const int a = j - 1, b = j - 2, c = j - 3, d = j - 4;
    const double* ra = Row(a);
    const double* rb = Row(b);
    const double* rc = Row(c);
    const double* rd = Row(d);
    const double xa = x[a] * inv_[static_cast<std::size_t>(a)];
    const double xb = (x[b] - ra[b] * xa) * inv_[static_cast<std::size_t>(b)];
    const double xc = (x[c] - ra[c] * xa - rb[c] * xb) * inv_[static_cast<std::size_t>(c)];
    const double xd = (x[d] - ra[d] * xa - rb[d] * xb - rc[d] * xc) * inv_[static_cast<std::size_t>(d)];
    x[a] = xa;
    x[b] = xb;
    x[c] = xc;
    x[d] = xd;
#pragma omp simd
    for (int i = 0; i < d; ++i) x[i] -= (xa * ra[i] + xb * rb[i]) + (xc * rc[i] + xd * rd[i]);
  }
  for (--j; j >= 0; --j) {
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
  // form (Forward()), the accumulation in registers. (The row-wise axpy form chained every update
  // of a b-wide row through memory: store-forwarding stalls.)
  const auto K = static_cast<std::size_t>(std::max(k, 1));
  for (int j = 0; j < b; ++j) {
    double* xj = X + static_cast<std::size_t>(j) * K;
    for (int i = 0; i < k; ++i) xj[i] = C[static_cast<std::size_t>(i) * B + static_cast<std::size_t>(j)];
  }
  int j0 = 0;
  for (; j0 + 2 <= b; j0 += 2)
    ForwardPair(X + static_cast<std::size_t>(j0) * K, X + static_cast<std::size_t>(j0 + 1) * K);
  if (j0 < b) Forward(X + static_cast<std::size_t>(j0) * K);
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
  // The rotations form a chain (rotation j needs row j's pivot pair after rotation j - 1). It runs
  // on a_j (row j's entry j after rotation j - 1) and h2_j = a_j^2 + b_j^2 (b_j: its entry j + 1,
  // which no earlier rotation touches) without waiting on the square root: with row j + 1's entries
  // x0 (column j, rotated up to j - 1) and x1 (column j + 1),
  //   t = a_j x1 - b_j x0 = h_j a_{j+1},   h2_{j+1} = t^2 / h2_j + b_{j+1}^2,   a_{j+1} = t / h_j,
  // so h2 advances by a division and the square roots, which only the rows below need, overlap.
  double* base = a_.data();
  double a = 0.0, h2 = 0.0;
  if (i + 1 < k) {
    const double* ri = Row(i);
    a = ri[i];
    h2 = a * a + ri[i + 1] * ri[i + 1];
  }
  for (int j = i; j + 1 < k; ++j) {
    double* rj = base + static_cast<std::size_t>(j) * stride_;
    const double b = rj[j + 1];
    const double h = std::sqrt(h2);  // entries of a Cholesky factor: no overflow
    const double inv_h = 1.0 / h;
    const double c = a * inv_h, s = b * inv_h;
    double* x = rj + stride_ + j;  // row j + 1, column j
    if (j + 2 < k) {
      const double t = a * x[1] - b * x[0];
      const double b_next = x[2];
      h2 = t * t / h2 + b_next * b_next;
      a = t * inv_h;
    }
    c_[j] = c;
    s_[j] = s;
    rj[j] = h;
    rj[j + 1] = 0.0;
    inv_[static_cast<std::size_t>(j)] = inv_h;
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
