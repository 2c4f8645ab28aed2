#pragma once
// Synthetic QPs of the condensed-MPC family, for the QP tests and benchmarks (not the product's
// MPC formulation, which is condensed_mpc.hpp). A scalar plant x+ = a x + b1 u1 + b2 u2 + w,
// horizon N, stage-major variables [u1_k, u2_k (, s_k)] and rows [rate1_k, rate2_k (, soft_hi_k,
// soft_lo_k)]:
//   sum_k q (x_{k+1} - r_{k+1})^2 + r1 u1_k^2 + r2 u2_k^2 + s1 du1_k^2 + s2 du2_k^2
//         (+ rho2 s_k^2 + rho1 s_k)
//   |u_i,k| <= u_max, |u_i,k - u_i,k-1| <= du_max (u_-1 = u_prev), |x_{k+1}| <= y_max + s_k, s_k >= 0.

#include <Eigen/Dense>

#include <cstdint>
#include <vector>

#include "rigmpc/mpc/qp_problem.hpp"

namespace rigmpc {

struct SyntheticMpcOptions {
  int horizon{20};
  double a{0.99723}, b1{0.06487}, b2{0.05730}, w{0.0};
  double q{1.0}, r1{1e-3}, r2{2e-2}, s1{1e-2}, s2{1e-2};
  double u_max{2.5};
  double du_max{0.0};           // 0: no rate rows
  bool soft_speed_limit{false};  // adds the slack s_k and two rows per stage
  double y_max{6.5};
  double slack_quadratic{1e-2}, slack_linear{1e2};
};

class SyntheticMpc {
 public:
  explicit SyntheticMpc(const SyntheticMpcOptions& options);

  int n() const { return stage_vars_ * options_.horizon; }
  int m() const { return stage_rows_ * options_.horizon; }
  int stage_vars() const { return stage_vars_; }
  int stage_rows() const { return stage_rows_; }
  const SyntheticMpcOptions& options() const { return options_; }

  /// H and A, with the vectors of Update(0, 0, zeros).
  QpData Fixed() const;
  /// The vectors for state x0, previous input u_prev and preview r (size N: r_1..r_N).
  void Update(double x0, const Eigen::Vector2d& u_prev, const Eigen::Ref<const Eigen::VectorXd>& r,
              QpData* qp) const;
  double Plant(double x, const Eigen::Vector2d& u) const;

 private:
  SyntheticMpcOptions options_;
  int stage_vars_, stage_rows_;
  Eigen::MatrixXd gamma_;  // N x n: x_{k+1} = free_{k+1} + gamma_ z
  Eigen::MatrixXd H_, A_;
};

/// A closed-loop sequence: H and A in `qp`, then each tick's vectors.
struct SyntheticQpSequence {
  QpData qp;
  int stage_vars{}, stage_rows{};
  std::vector<Eigen::VectorXd> g, lb, ub, lbA, ubA;
  int size() const { return static_cast<int>(g.size()); }
  /// Copies tick t's vectors into qp.
  void Load(int t, QpData* out) const;
};

/// Runs the dense solver in closed loop on the model with a reference of random steps and a 4 Hz
/// sine (seeded), recording each tick's QP vectors.
SyntheticQpSequence MakeSyntheticSequence(const SyntheticMpcOptions& options, int ticks,
                                  std::uint32_t seed);

}  // namespace rigmpc
