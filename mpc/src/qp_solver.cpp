#include "rigmpc/mpc/qp_solver.hpp"

#include <algorithm>
#include <stdexcept>

#include "rigmpc/mpc/qp_dense.hpp"
#include "rigmpc/mpc/qp_ipopt.hpp"
#include "rigmpc/mpc/qp_sparse.hpp"

namespace rigmpc {

void ShiftActiveSet(std::span<const ActiveSide> old, int n, int stage_vars, int stage_rows,
                    std::span<ActiveSide> out) noexcept {
  const int m = static_cast<int>(old.size()) - n;
  // One stage of `count` entries of size `stage` from `offset`: the last whole stage repeats.
  auto shift = [&](int offset, int count, int stage) {
    const int staged = stage > 0 ? count - count % stage : 0;
    for (int k = 0; k < count; ++k) {
      const int source = k < staged ? std::min(k + stage, staged - stage + k % stage) : k;
      out[static_cast<std::size_t>(offset + k)] = old[static_cast<std::size_t>(offset + source)];
    }
  };
  shift(0, n, stage_vars);
  shift(n, m, stage_rows);
}

void QpSolver::ResizeOutputs(const QpDims& dims) {
  dims_ = dims;
  solution_ = Eigen::VectorXd::Zero(dims.n);
  multipliers_ = Eigen::VectorXd::Zero(dims.constraints());
  active_set_.assign(static_cast<std::size_t>(dims.constraints()), ActiveSide::kInactive);
}

namespace {

// One entry per backend: add a row here to add a backend.
struct Backend {
  const char* name;
  bool (*available)();
  std::unique_ptr<QpSolver> (*make)(const QpSettings&);
};

const Backend kBackends[] = {
    {DenseQpSolver::kName, [] { return DenseQpSolver::available(); },
     [](const QpSettings& s) -> std::unique_ptr<QpSolver> {
       return std::make_unique<DenseQpSolver>(s);
     }},
    {IpoptQpSolver::kName, [] { return IpoptQpSolver::available(); },
     [](const QpSettings& s) -> std::unique_ptr<QpSolver> {
       return std::make_unique<IpoptQpSolver>(s);
     }},
    {SparseQpSolver::kName, [] { return SparseQpSolver::available(); },
     [](const QpSettings& s) -> std::unique_ptr<QpSolver> {
       return std::make_unique<SparseQpSolver>(s);
     }},
};

}  // namespace

std::vector<std::string> QpBackendNames() {
  std::vector<std::string> names;
  for (const Backend& b : kBackends) names.emplace_back(b.name);
  return names;
}

bool QpBackendAvailable(std::string_view name) {
  for (const Backend& b : kBackends) {
    if (name == b.name) return b.available();
  }
  return false;
}

std::unique_ptr<QpSolver> MakeQpSolver(std::string_view name, const QpSettings& settings) {
  std::string known;
  for (const Backend& b : kBackends) {
    if (name == b.name) {
      if (!b.available()) {
        throw std::invalid_argument("QP backend '" + std::string(name) +
                                    "' is not available in this build");
      }
      return b.make(settings);
    }
    known += known.empty() ? "" : ", ";
    known += b.name;
  }
  throw std::invalid_argument("unknown QP backend '" + std::string(name) + "' (known: " + known +
                              ")");
}

}  // namespace rigmpc
