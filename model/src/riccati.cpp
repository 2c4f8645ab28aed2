#include "rigmpc/model/riccati.hpp"

#include <cmath>
#include <stdexcept>

namespace rigmpc {

DareSolution SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                       const Eigen::MatrixXd& R) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != B.cols() ||
      R.cols() != B.cols())
    throw std::invalid_argument("SolveDare: inconsistent sizes");
  Eigen::LLT<Eigen::MatrixXd> r_llt(R);
  if (r_llt.info() != Eigen::Success) throw std::invalid_argument("SolveDare: R must be positive definite");

  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd Ak = A;
  Eigen::MatrixXd Gk = B * r_llt.solve(B.transpose());
  Eigen::MatrixXd Hk = Q;
  for (int it = 1; it <= 100; ++it) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> W(I + Gk * Hk);
    const Eigen::MatrixXd WinvA = W.solve(Ak);
    const Eigen::MatrixXd WinvG = W.solve(Gk);
    const Eigen::MatrixXd Hnext = Hk + Ak.transpose() * Hk * WinvA;
    Gk = Gk + Ak * WinvG * Ak.transpose();
    Ak = Ak * WinvA;
    const double change = (Hnext - Hk).norm();
    Hk = 0.5 * (Hnext + Hnext.transpose());
    if (!Hk.allFinite() || !std::isfinite(change)) break;
    if (change <= 1e-14 * (1.0 + Hk.norm())) {
      DareSolution s;
      s.P = Hk;
      const Eigen::MatrixXd BtP = B.transpose() * s.P;
      s.K = (R + BtP * B).ldlt().solve(BtP * A);
      s.iterations = it;
      // A stabilizing solution puts every closed-loop eigenvalue inside the unit circle.
      const Eigen::VectorXcd eig = (A - B * s.K).eigenvalues();
      if (eig.cwiseAbs().maxCoeff() >= 1.0) break;
      return s;
    }
  }
  throw std::runtime_error("SolveDare: the doubling algorithm did not converge");
}

KalmanGain SteadyStateKalman(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, const Eigen::MatrixXd& W,
                             const Eigen::MatrixXd& V) {
  // Duality: the filter's predicted covariance solves the DARE of (A', C', W, V).
  const DareSolution dual = SolveDare(A.transpose(), C.transpose(), W, V);
  KalmanGain g;
  g.P = dual.P;
  const Eigen::MatrixXd S = C * g.P * C.transpose() + V;
  g.L = g.P * C.transpose() * S.inverse();
  return g;
}

}  // namespace rigmpc
