#pragma once
// The QP sequence of a closed-loop run: the MPC's QP at every tick (H and A fixed per region, the
// vectors per tick, the solution it used), so that every backend, and solvers outside rigmpc, can
// be timed on the very same problems. Stored as JSON (format in the README, "QP sequence files").

#include <Eigen/Dense>

#include <string>
#include <vector>

#include "rigmpc/mpc/mpc_config.hpp"
#include "rigmpc/mpc/qp_problem.hpp"
#include "rigmpc/mpc/qp_solver.hpp"
#include "rigmpc/bench/closed_loop.hpp"

namespace rigmpc {

struct QpSequenceTick {
  int qp{};                  // index into QpSequence::problems (the region)
  Eigen::VectorXd g, lb, ub, lbA, ubA;
  Eigen::VectorXd z;         // the solution the closed loop used
};

struct QpSequence {
  int horizon{};
  int stage_vars{};          // decision variables per stage (for warm-start shifting)
  int stage_rows{};          // general rows per stage
  std::vector<QpData> problems;   // H, A (and the box) per region; vectors of the first tick
  std::vector<QpSequenceTick> ticks;
};

/// Runs the MPC (config `mpc` with `horizon` overriding) on each scenario against the emulator and
/// records every tick's QP.
QpSequence RecordQpSequence(const SimulationSetup& setup, MpcConfig mpc, const std::vector<Scenario>& scenarios);

void WriteQpSequence(const QpSequence& seq, const std::string& path);
/// Throws ConfigError naming the file and the field for a malformed file.
QpSequence ReadQpSequence(const std::string& path);

struct SolveTiming {
  std::string backend;
  int horizon{};
  double median_us{}, p99_us{}, max_us{};
  double iterations_median{};
  int ticks{};
  int failures{};             // ticks whose status was not solved
  double max_objective_gap{}; // vs the recorded solution, relative
};

/// Times `backend` on every tick of the sequence (`passes` times; per-tick minimum over passes),
/// warm-started from the previous tick's active set as the MPC does. "matvec" and "unconstrained"
/// time the floors: one Hessian-vector product and the unconstrained solve.
/// `stride` > 1 times every stride-th tick only (Ipopt takes milliseconds a QP).
SolveTiming TimeBackend(const QpSequence& seq, const std::string& backend, int passes, int stride = 1);

}  // namespace rigmpc
