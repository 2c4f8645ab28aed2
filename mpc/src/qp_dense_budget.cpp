#include "rigmpc/mpc/qp_dense_budget.hpp"

#include <algorithm>

namespace rigmpc {

namespace {

// Upper bounds on the cost of a solve's parts, at n variables, m general rows of nnz nonzeros and
// a working set of w rows (fits to bench/qp_bench.cpp BM_DenseHardTicks and DenseClosedLoop):
//   fixed part (z_unc = -H^-1 g, the first scan, the outputs): 0.3 + 0.0002 n^2 us
//   one working-set change: 0.3 + 0.012 n + 0.00025 n w us
// General rows add to both: each change scans them (a call per row, nnz(A) multiply-adds) and
// their Schur entries cost a sparse dot each.
constexpr double kFixedUs0 = 0.3, kFixedUsPerN2 = 0.0002;
constexpr double kChangeUs0 = 0.3, kChangeUsPerVar = 0.012, kChangeUsPerNW = 0.00025;
constexpr double kUsPerRow = 0.02, kUsPerNnz = 0.0006;
// Safety factor on the fits: with it, measured time / charged bound stays below 1 on the
// closed-loop QPs whose bound is >= 100 us (qp_bench DenseClosedLoop, time_over_bound_max_100us:
// 1.13 at N = 200 with 1.25, 0.93 with 1.6); solves charged less can exceed their (small) bound.
constexpr double kMargin = 1.6;
// Factor updates: at least 2 multiply-adds per ns (measured 3 on block appends at n = 400).
constexpr double kNsPerFma = 0.5;
constexpr int kMinCap = 8;
constexpr int kMaxCap = 20000;

double FixedUs(int n, int m, int nnz) noexcept {
  return kMargin * (kFixedUs0 + kFixedUsPerN2 * n * static_cast<double>(n) + kUsPerRow * m + kUsPerNnz * nnz);
}
double ChangeUs(int n, int m, int w, int nnz) noexcept {
  return kMargin * (kChangeUs0 + kChangeUsPerVar * n + kChangeUsPerNW * n * static_cast<double>(w) +
                    kUsPerRow * m + kUsPerNnz * nnz);
}

}  // namespace

void DenseWorkBudget::Configure(int n, int m, int nnz, double budget_us, int explicit_cap) noexcept {
  n_ = n;
  m_ = m;
  nnz_ = nnz;
  budget_us_ = budget_us;
  explicit_cap_ = explicit_cap > 0;
  cap_ = explicit_cap_ ? explicit_cap : WorstCaseCap(n, m, nnz, budget_us);
  left_us_ = budget_us;
}

int DenseWorkBudget::WorstCaseCap(int n, int m, int nnz, double budget_us) noexcept {
  n = std::max(n, 1);
  return std::clamp(static_cast<int>((budget_us - rigmpc::FixedUs(n, m, nnz)) / rigmpc::ChangeUs(n, m, n, nnz)),
                    kMinCap, kMaxCap);
}

double DenseWorkBudget::FixedUs() const noexcept { return rigmpc::FixedUs(n_, m_, nnz_); }
double DenseWorkBudget::ChangeUs(int w) const noexcept { return rigmpc::ChangeUs(n_, m_, w, nnz_); }

void DenseWorkBudget::Start(double budget_us) noexcept {
  budget_us_ = budget_us;
  left_us_ = budget_us - FixedUs();
}

int DenseWorkBudget::Afford(int done, int want, int w) noexcept {
  if (explicit_cap_) return std::clamp(cap_ - done, 0, want);
  int k = 0;
  while (k < want) {
    const double cost = ChangeUs(std::min(n_, w + k + 1));
    if (cost > left_us_ && done + k >= kMinCap) break;
    left_us_ -= cost;
    ++k;
  }
  return k;
}

void DenseWorkBudget::Refund(int count, int w) noexcept {
  if (!explicit_cap_ && count > 0) left_us_ += count * ChangeUs(w);
}

void DenseWorkBudget::ChargeFactorWork(double fmas, double changes, int w) noexcept {
  left_us_ -= kMargin * kNsPerFma * 1e-3 * fmas + changes * ChangeUs(w);
}

}  // namespace rigmpc
