#pragma once
// "ipopt": the reference backend. The same QP through Ipopt's TNLP interface (interior point,
// Mehrotra predictor-corrector, constant Hessian and Jacobians declared, tol 1e-10 by default).
// It allocates in Solve() (allocation_free() is false) and ignores warm starts. Multipliers are
// mapped to the convention of qp_problem.hpp: y = z_U - z_L on the bounds, Ipopt's lambda on the
// rows; for fixed variables (lb == ub, which Ipopt removes) y comes from stationarity.

#include <memory>

#include "rigmpc/mpc/qp_solver.hpp"

namespace rigmpc {

class IpoptQpSolver final : public QpSolver {
 public:
  IpoptQpSolver();
  explicit IpoptQpSolver(const QpSettings& settings);
  ~IpoptQpSolver() override;

  static constexpr const char* kName = "ipopt";
  static bool available() noexcept { return true; }

  std::string_view name() const noexcept override { return kName; }
  bool allocation_free() const noexcept override { return false; }

  void Setup(const QpData& qp) override;
  bool UpdateVectors(const Eigen::Ref<const Eigen::VectorXd>& g,
                     const Eigen::Ref<const Eigen::VectorXd>& lb,
                     const Eigen::Ref<const Eigen::VectorXd>& ub,
                     const Eigen::Ref<const Eigen::VectorXd>& lbA,
                     const Eigen::Ref<const Eigen::VectorXd>& ubA) noexcept override;
  QpResult Solve() noexcept override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rigmpc
