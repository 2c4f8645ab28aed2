#pragma once
// The report's LQR (section 3.4, "simple state feedback"), as a baseline.
//
// dlqr on the single-state model x[k+1] = Ad x[k] + Bd u[k] (exact ZOH of eq. 3.9, per region):
// K = (R + Bd' P Bd)^-1 Bd' P Ad with P the stabilizing DARE solution (model/riccati.hpp), u = -K x.
// The reference enters through a feedforward, the steady state (x_ref, u_ref) = (r, N r) with the
// cheapest u_ref in the R norm that holds r on the model:
//   N = R^-1 Bd' (1 - Ad) / (Bd R^-1 Bd'),   u = N r - K (y - r).
// The model works in deviation coordinates: it has no dead zone, while the rig's motors need
// about 1.04 V before they move. Without an integrator the LQR therefore settles with an offset
// (the report's figure 3.2 shows it); LQI removes it.
//
// Because P >= Q, the gains are bounded below: the report's K = [-0.0368; -0.0065] cannot come
// from dlqr on these matrices (tests/control/lqr_test.cpp checks the scalar DARE in closed form).

#include <Eigen/Dense>
#include <array>
#include <string>
#include <string_view>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/control/region_selector.hpp"
#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

struct LqrConfig {
  double Q{1.0};                  // state weight
  std::array<double, 2> R{1.0, 5.0};  // input weights (diagonal)
};
/// Reads the `lqr` section; errors name file:line:col and lqr.key.
LqrConfig ParseLqrConfig(const YamlNode& lqr);

struct LqrGains {
  DiscreteScalarModel model;
  double P{};                     // the DARE solution
  Eigen::Vector2d K{Eigen::Vector2d::Zero()};   // u = -K x
  Eigen::Vector2d N{Eigen::Vector2d::Zero()};   // feedforward u_ref = N r
  double closed_loop_pole{};      // Ad - Bd K
};
LqrGains DesignLqr(const DiscreteScalarModel& model, const LqrConfig& config);

class LqrController final : public Controller {
 public:
  /// gains indexed by Index(Region).
  LqrController(std::string name, const std::array<LqrGains, 2>& gains, const ControlLimits& limits);

  std::string_view name() const noexcept override { return name_; }
  /// The baselines read only the measurement; the estimator still models the friction so that its
  /// logged y_hat and d_hat (the brake) stay meaningful and its outlier test sees the real plant.
  bool uses_friction_model() const noexcept override { return true; }
  void Reset(double y0) noexcept override { selector_.Reset(y0); }
  ControlOutput Compute(const ControlInput& in) noexcept override;

  const std::array<LqrGains, 2>& gains() const noexcept { return gains_; }

 private:
  std::string name_;
  std::array<LqrGains, 2> gains_;
  ControlLimits limits_;
  RegionSelector selector_;
};

/// Both regions' gains from a plant config.
std::array<LqrGains, 2> DesignLqr(const PlantConfig& plant, const LqrConfig& config);

}  // namespace rigmpc
