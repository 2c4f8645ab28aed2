#pragma once
// The dense solver's iteration cap as a time budget (qp_dense.hpp, "Iteration cap and time
// budget"). Active-set methods have no useful polynomial bound on their changes, so the cap is the
// number of working-set changes whose cost bounds fit in the budget: each solve starts with the
// budget less a fixed part, each change is charged its bound at the working-set size it reaches,
// and the warm start's factor work is charged by its multiply-adds. An explicit cap (> 0) counts
// changes instead. Every bound is a fit to the measured cost (bench/qp_bench.cpp) times a margin.

namespace rigmpc {

class DenseWorkBudget {
 public:
  /// For a QP with n variables, m general rows holding nnz nonzeros; cap() is the worst case at
  /// budget_us; explicit_cap > 0 replaces the time budget by a plain count of changes.
  void Configure(int n, int m, int nnz, double budget_us, int explicit_cap) noexcept;

  /// The changes that fit budget_us when every one is at the largest working set (w = n).
  static int WorstCaseCap(int n, int m, int nnz, double budget_us) noexcept;
  int cap() const noexcept { return cap_; }

  /// A new solve of budget_us: that less the fixed part (z_unc, the first scan, the outputs).
  void Start(double budget_us) noexcept;
  /// How many of `want` further changes fit after `done` of them, the working set at w rows before
  /// the first; charges those (never fewer than 8 in a solve).
  int Afford(int done, int want, int w) noexcept;
  /// Gives back `count` changes charged and not made, at their smallest charge (size w).
  void Refund(int count, int w) noexcept;
  /// Factor work of `fmas` multiply-adds plus `changes` changes at working-set size w.
  void ChargeFactorWork(double fmas, double changes, int w) noexcept;

  /// What the current solve has charged so far [us] (fixed part included; under an explicit cap
  /// the changes are counted, not charged, and only the factor work and the fixed part show).
  double charged_us() const noexcept { return budget_us_ - left_us_; }

 private:
  double FixedUs() const noexcept;
  double ChangeUs(int w) const noexcept;

  int n_{0}, m_{0}, nnz_{0}, cap_{0};
  bool explicit_cap_{false};
  double budget_us_{0.0}, left_us_{0.0};
};

}  // namespace rigmpc
