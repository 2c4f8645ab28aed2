#pragma once
// QPs for the QP tests: randomized condensed-MPC QPs (qp_synthetic.hpp with random plants,
// weights, limits and states) and small degenerate cases.

#include <cstdint>
#include <string>
#include <vector>

#include "rigmpc/mpc/qp_problem.hpp"
#include "rigmpc/mpc/qp_synthetic.hpp"

namespace rigmpc::testing {

struct NamedQp {
  std::string name;
  QpData qp;
  int stage_vars{0}, stage_rows{0};
};

/// A random QP of the condensed-MPC family (seeded); with_rows forces rate-limit rows.
NamedQp RandomMpcQp(std::uint32_t seed, bool with_rows = false);

/// Degenerate but feasible QPs: every bound active, fixed variables, a row parallel to a bound,
/// equality rows, more active constraints than variables, an already-feasible optimum, m = 0.
std::vector<NamedQp> DegenerateQps();

/// Infeasible QPs: lbA > ubA, lb > ub, a row that contradicts the box.
std::vector<NamedQp> InfeasibleQps();

}  // namespace rigmpc::testing
