// The Ipopt backend: a TNLP over the stored QP (qp_ipopt.hpp).
#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <vector>

#include "rigmpc/mpc/qp_ipopt.hpp"
#include "rigmpc/mpc/qp_kkt.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wpedantic"
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#pragma GCC diagnostic pop

namespace rigmpc {

namespace {

constexpr double kIpoptInfinity = 1e20;  // beyond Ipopt's default nlp_*_bound_inf of 1e19
constexpr int kDefaultMaxIterations = 3000;

double Finite(double bound) {
  return std::clamp(bound, -kIpoptInfinity, kIpoptInfinity);
}

using Ipopt::Index;
using Ipopt::Number;

class QpTnlp final : public Ipopt::TNLP {
 public:
  explicit QpTnlp(const QpData* qp) : qp_(qp) {
    const QpDims d = qp->dims();
    for (int j = 0; j < d.m_general; ++j) {
      for (int i = 0; i < d.n; ++i) {
        if (qp->A(j, i) != 0.0) {
          jac_row_.push_back(j);
          jac_col_.push_back(i);
        }
      }
    }
    x_.setZero(d.n);
    z_l_.setZero(d.n);
    z_u_.setZero(d.n);
    lambda_.setZero(d.m_general);
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    const QpDims d = qp_->dims();
    n = d.n;
    m = d.m_general;
    nnz_jac_g = static_cast<Index>(jac_row_.size());
    nnz_h_lag = d.n * (d.n + 1) / 2;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = Finite(qp_->lb(i));
      x_u[i] = Finite(qp_->ub(i));
    }
    for (Index j = 0; j < m; ++j) {
      g_l[j] = Finite(qp_->lbA(j));
      g_u[j] = Finite(qp_->ubA(j));
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (init_z || init_lambda) return false;
    if (init_x) {
      for (Index i = 0; i < n; ++i) x[i] = std::clamp(0.0, Finite(qp_->lb(i)), Finite(qp_->ub(i)));
    }
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj_value) override {
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    obj_value = 0.5 * z.dot(qp_->H * z) + qp_->g.dot(z);
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    Eigen::Map<Eigen::VectorXd>(grad_f, n) = qp_->H * z + qp_->g;
    return true;
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    if (m == 0) return true;
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    Eigen::Map<Eigen::VectorXd>(g, m) = qp_->A * z;
    return true;
  }

  bool eval_jac_g(Index, const Number*, bool, Index, Index nele_jac, Index* iRow, Index* jCol,
                  Number* values) override {
    for (Index e = 0; e < nele_jac; ++e) {
      if (values == nullptr) {
        iRow[e] = jac_row_[e];
        jCol[e] = jac_col_[e];
      } else {
        values[e] = qp_->A(jac_row_[e], jac_col_[e]);
      }
    }
    return true;
  }

  bool eval_h(Index n, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    Index e = 0;
    for (Index i = 0; i < n; ++i) {
      for (Index j = 0; j <= i; ++j, ++e) {
        if (values == nullptr) {
          iRow[e] = i;
          jCol[e] = j;
        } else {
          values[e] = obj_factor * qp_->H(i, j);
        }
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number*, const Number* lambda, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    z_l_ = Eigen::Map<const Eigen::VectorXd>(z_L, n);
    z_u_ = Eigen::Map<const Eigen::VectorXd>(z_U, n);
    if (m > 0) lambda_ = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    finalized_ = true;
  }

  void Reset() { finalized_ = false; }
  bool finalized() const { return finalized_; }
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& z_l() const { return z_l_; }
  const Eigen::VectorXd& z_u() const { return z_u_; }
  const Eigen::VectorXd& lambda() const { return lambda_; }

 private:
  const QpData* qp_;
  std::vector<Index> jac_row_, jac_col_;
  Eigen::VectorXd x_, z_l_, z_u_, lambda_;
  bool finalized_{false};
};

QpStatus MapStatus(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Solved_To_Acceptable_Level: return QpStatus::kSolved;
    case Ipopt::Infeasible_Problem_Detected: return QpStatus::kInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded: return QpStatus::kMaxIterations;
    default: return QpStatus::kNumericalError;
  }
}

}  // namespace

struct IpoptQpSolver::Impl {
  QpData qp;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<QpTnlp> tnlp;
};

IpoptQpSolver::IpoptQpSolver() : IpoptQpSolver(QpSettings{}) {}

IpoptQpSolver::IpoptQpSolver(const QpSettings& settings) : impl_(std::make_unique<Impl>()) {
  settings_ = settings;
}

IpoptQpSolver::~IpoptQpSolver() = default;

void IpoptQpSolver::Setup(const QpData& qp) {
  ValidateQpData(qp);
  auto impl = std::make_unique<Impl>();
  impl->qp = qp;
  impl->qp.H = 0.5 * (qp.H + qp.H.transpose());
  if (qp.A.rows() == 0) impl->qp.A.resize(0, qp.H.rows());
  impl->app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *impl->app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetNumericValue("tol", settings_.ipopt_tolerance);
  o.SetNumericValue("acceptable_tol", 1e3 * settings_.ipopt_tolerance);
  o.SetIntegerValue("max_iter",
                    settings_.max_iterations > 0 ? settings_.max_iterations : kDefaultMaxIterations);
  o.SetStringValue("mehrotra_algorithm", "yes");
  o.SetStringValue("hessian_constant", "yes");
  o.SetStringValue("jac_c_constant", "yes");
  o.SetStringValue("jac_d_constant", "yes");
  o.SetNumericValue("bound_relax_factor", 0.0);
  if (impl->app->Initialize() != Ipopt::Solve_Succeeded) {
    throw std::invalid_argument("IpoptQpSolver: Ipopt failed to initialize");
  }
  impl->tnlp = new QpTnlp(&impl->qp);
  impl_ = std::move(impl);
  ResizeOutputs(qp.dims());
}

bool IpoptQpSolver::UpdateVectors(const Eigen::Ref<const Eigen::VectorXd>& g,
                                  const Eigen::Ref<const Eigen::VectorXd>& lb,
                                  const Eigen::Ref<const Eigen::VectorXd>& ub,
                                  const Eigen::Ref<const Eigen::VectorXd>& lbA,
                                  const Eigen::Ref<const Eigen::VectorXd>& ubA) noexcept {
  if (Ipopt::IsNull(impl_->tnlp)) return false;
  const QpDims d = dims_;
  if (g.size() != d.n || lb.size() != d.n || ub.size() != d.n || lbA.size() != d.m_general ||
      ubA.size() != d.m_general) {
    return false;
  }
  impl_->qp.g = g;
  impl_->qp.lb = lb;
  impl_->qp.ub = ub;
  impl_->qp.lbA = lbA;
  impl_->qp.ubA = ubA;
  return true;
}

QpResult IpoptQpSolver::Solve() noexcept {
  QpResult result;
  if (Ipopt::IsNull(impl_->tnlp)) return result;
  const QpData& qp = impl_->qp;
  const QpDims d = dims_;
  try {
    if ((qp.lb.array() > qp.ub.array()).any() ||
        (d.m_general > 0 && (qp.lbA.array() > qp.ubA.array()).any())) {
      result.status = QpStatus::kInfeasible;
    } else if (!qp.g.allFinite()) {
      result.status = QpStatus::kNumericalError;
    } else {
      impl_->tnlp->Reset();
      const Ipopt::ApplicationReturnStatus status =
          impl_->app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(impl_->tnlp));
      result.status = MapStatus(status);
      if (Ipopt::IsValid(impl_->app->Statistics())) {
        result.iterations = impl_->app->Statistics()->IterationCount();
      }
    }
    const QpTnlp& t = *impl_->tnlp;
    if (t.finalized() && t.x().allFinite()) {
      solution_ = t.x();
      multipliers_.head(d.n) = t.z_u() - t.z_l();
      if (d.m_general > 0) multipliers_.tail(d.m_general) = t.lambda();
      // Fixed variables are parameters inside Ipopt: their multipliers from stationarity.
      Eigen::VectorXd r = qp.H * solution_ + qp.g;
      if (d.m_general > 0) r += qp.A.transpose() * multipliers_.tail(d.m_general);
      for (int i = 0; i < d.n; ++i) {
        if (qp.lb(i) == qp.ub(i)) multipliers_(i) = -r(i);
      }
    } else {
      solution_.setZero();
      multipliers_.setZero();
      if (result.status == QpStatus::kSolved) result.status = QpStatus::kNumericalError;
    }
    if (result.status != QpStatus::kSolved) {
      solution_ = solution_.cwiseMax(qp.lb).cwiseMin(qp.ub);
      for (int i = 0; i < d.n; ++i) {
        if (!std::isfinite(solution_(i))) solution_(i) = 0.0;
      }
    }
    result.objective = QpObjective(qp, solution_);
    result.max_violation = MaxViolation(qp, solution_);
    int active = 0;
    for (int k = 0; k < d.constraints(); ++k) {
      const double y = multipliers_(k);
      const bool on = std::abs(y) > 1e-7;
      active_set_[k] = !on ? ActiveSide::kInactive
                           : (y > 0.0 ? ActiveSide::kUpper : ActiveSide::kLower);
      active += on ? 1 : 0;
    }
    result.active_constraints = active;
  } catch (const std::exception&) {
    result.status = QpStatus::kNumericalError;
  } catch (...) {
    result.status = QpStatus::kNumericalError;
  }
  return result;
}

}  // namespace rigmpc
