#pragma once
// The report's LQI (section 3.4, "state feedback with an integrator", figure 3.5), as a baseline.
//
// Structure: an integrator of e = r - y, discretized by Tustin, whose output is multiplied by Ki,
// then a state feedback on [y; Ki xi]:
//   xi[k] = xi[k-1] + Ts/2 (e[k] + e[k-1]),   u = -K [y; Ki xi]      (K is 2 x 2)
// The reference enters only through the integrator (no feedforward): that is why it lags at 4 Hz.
//
// Design: dlqr on the model augmented with the scaled integrator state z = Ki xi,
//   [x; z][k+1] = [[Ad, 0], [-Ki Ts, 1]] [x; z][k] + [[Bd], [0 0]] u[k]      (MATLAB lqi's form)
// with Q = diag(q_x, q_z) and R = diag(r1, r2): the report's final tuning Ki = 500, Q = 1,
// R = diag(1, 20). Putting Ki into the design model is equivalent to weighting the unscaled
// integrator with Ki^2. The literal reading (K from Q = 1 on the unscaled integrator, then the
// output scaled by 500 after the design) is unstable on the model (closed-loop |z| = 1.0055, about
// 13 Hz): docs/baselines.md, tests/control/lqi_test.cpp.
//
// Anti-windup by back-calculation under the same command limits as every controller: when u is
// clamped, z moves by the least-squares step that brings -K [y; z] to the clamped command,
// scaled by Ts/Tt (capped at 1).

#include <Eigen/Dense>
#include <array>
#include <complex>
#include <string>
#include <string_view>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/control/region_selector.hpp"
#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

struct LqiConfig {
  std::array<double, 2> Q{1.0, 1.0};    // diag weights of [x, Ki xi]
  std::array<double, 2> R{1.0, 20.0};   // diag input weights
  double Ki{500.0};                     // the multiplier on the integrator's output
  double tracking_time{0.005};          // back-calculation time constant [s]
  bool anti_windup{true};               // not in the YAML: tests switch it off
};
/// Reads the `lqi` section; errors name file:line:col and lqi.key.
LqiConfig ParseLqiConfig(const YamlNode& lqi);

struct LqiGains {
  DiscreteScalarModel model;
  double Ki{};
  Eigen::Matrix2d K{Eigen::Matrix2d::Zero()};   // u = -K [x; Ki xi]; rows = motors
  Eigen::Matrix2d P{Eigen::Matrix2d::Zero()};
  std::array<std::complex<double>, 2> poles{};  // of the implemented loop (Tustin integrator)
};
/// Designs on the augmented model above with the integrator scaled by config.Ki.
LqiGains DesignLqi(const DiscreteScalarModel& model, const LqiConfig& config);
std::array<LqiGains, 2> DesignLqi(const PlantConfig& plant, const LqiConfig& config);

/// The implemented loop (Tustin integrator, output times Ki, u = -K [y; Ki xi]) on the linear
/// model, with state [x; s], s the integrator's state: x[k+1] = M [x; s] + m r.
struct LqiLoop {
  Eigen::Matrix2d M;
  Eigen::Vector2d m;
};
LqiLoop LqiClosedLoop(const DiscreteScalarModel& model, const Eigen::Matrix2d& K, double Ki);
std::array<std::complex<double>, 2> LqiClosedLoopPoles(const DiscreteScalarModel& model,
                                                        const Eigen::Matrix2d& K, double Ki);
/// The linear closed loop's response y/r at w [rad/s].
std::complex<double> LqiClosedLoopResponse(const DiscreteScalarModel& model, const Eigen::Matrix2d& K,
                                           double Ki, double w);

class LqiController final : public Controller {
 public:
  LqiController(std::string name, const std::array<LqiGains, 2>& gains, const LqiConfig& config,
                const ControlLimits& limits);

  std::string_view name() const noexcept override { return name_; }
  /// The baselines read only the measurement; the estimator still models the friction so that its
  /// logged y_hat and d_hat (the brake) stay meaningful and its outlier test sees the real plant.
  bool uses_friction_model() const noexcept override { return true; }
  void Reset(double y0) noexcept override;
  ControlOutput Compute(const ControlInput& in) noexcept override;

  const std::array<LqiGains, 2>& gains() const noexcept { return gains_; }
  double integrator() const noexcept { return xi_; }

 private:
  std::string name_;
  std::array<LqiGains, 2> gains_;
  ControlLimits limits_;
  double back_calculation_{};
  RegionSelector selector_;
  double xi_{};
  double e_prev_{};
  bool has_prev_{false};
};

}  // namespace rigmpc
