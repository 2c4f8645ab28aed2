#pragma once
// The QP sequence of a closed-loop run: the MPC's QP at every tick (H and A fixed per region, the
// vectors per tick, the solution it used), so that every backend, and solvers outside rigmpc, can
// be timed on the very same problems. Stored as JSON (format in the README, "QP sequence files").

#include <Eigen/Dense>

#include <string>
#include <vector>

#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/mpc_config.hpp"
#include "rigmpc/mpc/qp_problem.hpp"
#include "rigmpc/mpc/qp_solver.hpp"
#include "rigmpc/harness/closed_loop.hpp"

namespace rigmpc {

struct QpSequenceTick {
  int qp{};                  // index into QpSequence::problems (the region)
  Eigen::VectorXd g, lb, ub, lbA, ubA;
  Eigen::VectorXd z;         // the solution the closed loop used
  // The MPC's inputs of the tick (Solve(x0, d, r, v_prev)), from which either form of the MPC
  // rebuilds its QP at any N: the speed and disturbance estimates, the reference preview
  // r[k+1 .. k+N], the effective commands of the previous tick. `reset`: the loop reset the MPC
  // (to reset_x0) before this tick (a new scenario).
  double x0{}, d{};
  std::vector<double> r;
  double v_prev[2]{};
  bool reset{false};
  double reset_x0{};
};

struct QpSequence {
  int horizon{};
  // The plant and MPC settings of the recording, and whether the ticks hold the MPC's inputs
  // (recorded sequences do; a file read by ReadQpSequence may not).
  PlantConfig plant;
  MpcConfig mpc;
  bool has_inputs{false};
  int stage_vars{};          // decision variables per stage (for warm-start shifting)
  int stage_rows{};          // general rows per stage
  std::vector<QpData> problems;   // H, A (and the box) per region; vectors of the first tick
  std::vector<QpSequenceTick> ticks;
};

/// Runs the condensed MPC on the dense solver (config `mpc` with `horizon` overriding; its
/// formulation and backend are not read) on each scenario against the emulator and records every
/// tick's QP and inputs.
QpSequence RecordQpSequence(const SimulationSetup& setup, MpcConfig mpc, const std::vector<Scenario>& scenarios);

void WriteQpSequence(const QpSequence& seq, const std::string& path);
/// Throws ConfigError naming the file and the field for a malformed file.
QpSequence ReadQpSequence(const std::string& path);

struct SolveTiming {
  std::string backend;
  std::string form;           // what was timed: "condensed QP" or "sparse MPC" (SparseMpc::Solve)
  int horizon{};
  double median_us{}, p99_us{}, max_us{};
  double iterations_median{};
  int ticks{};
  int failures{};             // ticks whose status was not solved
  double max_objective_gap{}; // vs the recorded solution, relative
  // Sparse MPC only: per iteration count, the ticks that took it and their median time, which
  // separates the cost of an interior-point iteration from the fixed cost of a tick.
  struct ByIterations {
    int iterations{}, ticks{};
    double median_us{};
  };
  std::vector<ByIterations> by_iterations;
};

/// The MPC's warm start (CondensedMpc::BuildWarmStart): `from`'s last active set shifted by one
/// stage (ShiftActiveSet) as the warm start of `to` (the solver of whichever region runs next,
/// `from` itself within a region). `warm` is scratch of size n + m.
void ShiftActiveSetInto(const QpSolver& from, QpSolver& to, int stage_vars, int stage_rows,
                        std::vector<ActiveSide>& warm);

/// Times `backend` on every tick of the sequence (`passes` times; per-tick minimum over passes),
/// warm-started from the previous tick's active set as the MPC does. "matvec" and "unconstrained"
/// time the floors: one Hessian-vector product and the unconstrained solve.
/// `stride` > 1 times every stride-th tick only (Ipopt takes milliseconds a QP).
/// "sparse" on a sequence with inputs times the sparse MPC (SparseMpc::Solve: its QP built from
/// the tick's inputs and solved by the SuiteSparse interior point, warm-started tick to tick as in
/// the loop, every tick in order); without inputs, the sparse backend on the condensed QPs.
SolveTiming TimeBackend(const QpSequence& seq, const std::string& backend, int passes, int stride = 1);

}  // namespace rigmpc
