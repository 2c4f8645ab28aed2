#pragma once
// What the condensed and the sparse MPC share beside their QPs: the input box of the effective
// commands and the steady-state targets it bounds, the gain schedule's region hysteresis, the
// fallback plan, and the reference a stage reads.

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cstddef>
#include <span>

#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/mpc/mpc_config.hpp"

namespace rigmpc {

/// Keeps the L1 split's Hessian positive definite along p + n (where the cost is linear) and the
/// slack's; small against every other curvature of the problem. Both forms carry it, so that they
/// have the same minimizer.
inline constexpr double kSplitCurvature = 1e-6;

/// The reference of stage i: the preview's, its last value past its end, `none` when it is empty.
inline double PreviewAt(std::span<const double> r, int i, double none) noexcept {
  return r.empty() ? none : r[std::min(static_cast<std::size_t>(i), r.size() - 1)];
}

/// Motor i's effective command in [lo[i], hi[i]], lo < 0 < hi.
struct InputBox {
  std::array<double, 2> lo{}, hi{};
  double Clamp(int i, double v) const noexcept {
    return std::clamp(v, lo[static_cast<std::size_t>(i)], hi[static_cast<std::size_t>(i)]);
  }
};

/// The box of the effective commands: each motor's command limits less its dead zone when the
/// feedforward inverts a dead band per drive. Throws std::invalid_argument when a dead zone leaves
/// no range.
InputBox EffectiveInputBox(const PlantConfig& plant, const MpcConfig& config);

/// The weight on the last stage's tracking error: the Riccati solution of the unconstrained
/// problem (config.terminal_cost) or the stage weight.
double TerminalWeight(const DiscreteScalarModel& m, const MpcConfig& config);

/// The box of one stage's decision variables: v1 at k, then v2 at k + 1, or v2 split into its
/// positive and negative parts at k + 1 and k + 2 (the L1 penalty on motor 2).
inline void WriteStageInputBounds(Eigen::VectorXd& lb, Eigen::VectorXd& ub, int k, bool split_v2,
                                  const InputBox& box) noexcept {
  lb(k) = box.lo[0];
  ub(k) = box.hi[0];
  if (split_v2) {
    lb(k + 1) = 0.0;
    ub(k + 1) = box.hi[1];
    lb(k + 2) = 0.0;
    ub(k + 2) = -box.lo[1];
  } else {
    lb(k + 1) = box.lo[1];
    ub(k + 1) = box.hi[1];
  }
}

/// The inputs that hold x = r against d in model m: motor 1 alone while its box allows, motor 2
/// only with what motor 1 at its limit cannot hold (exactly zero otherwise).
inline void SteadyStateTarget(const DiscreteScalarModel& m, const InputBox& box, double r, double d,
                              double out[2]) noexcept {
  const double need = (1.0 - m.Ad) * r;  // what the inputs must supply per tick to hold x = r
  const double alone = need / m.Bd(0) - d;
  out[0] = box.Clamp(0, alone);
  out[1] = out[0] == alone ? 0.0 : box.Clamp(1, (need - m.Bd(0) * (out[0] + d)) / m.Bd(1));
}

/// The gain schedule: the region changes once x0 is past the hysteresis band on the other side of
/// zero speed.
inline Region ScheduleRegion(Region current, double x0, double hysteresis) noexcept {
  if (current == Region::kPositive && x0 < -hysteresis) return Region::kNegative;
  if (current == Region::kNegative && x0 > hysteresis) return Region::kPositive;
  return current;
}

/// The fallback when the QP fails: the previous plan shifted by one stage (its last stage
/// repeated), or the targets without one; `first` is its first stage inside the box.
inline void FallbackPlan(bool have_plan, Eigen::VectorXd& plan_v, const Eigen::VectorXd& targets,
                         const InputBox& box, double first[2]) noexcept {
  const Eigen::Index n = plan_v.size();
  if (have_plan) {
    for (Eigen::Index k = 0; k + 2 < n; ++k) plan_v(k) = plan_v(k + 2);
  } else {
    for (Eigen::Index k = 0; k < n; ++k) plan_v(k) = targets(k);
  }
  first[0] = box.Clamp(0, plan_v(0));
  first[1] = box.Clamp(1, plan_v(1));
}

}  // namespace rigmpc
