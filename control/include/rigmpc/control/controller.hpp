#pragma once
// The controller interface behind which MPC, PI, LQR and LQI sit, so that --controller swaps them.
// Compute() is real-time safe: no allocation, no exception, no lock.

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>

namespace rigmpc {

struct ControlLimits {
  double u_min[2]{-2.5, -2.5};
  double u_max[2]{2.5, 2.5};
  double speed_limit{6.5};
};

struct ControlInput {
  long k{};                       // tick index; t = k Ts
  double t{};
  double y{};                     // measured speed (the last valid sample) [V]
  double y_hat{};                 // estimated speed [V]
  double d_hat{};                 // estimated input disturbance [motor-1 command V]
  // The estimated fraction of the friction on the shaft (model/friction.hpp); NaN: the config's.
  double shaft_fraction{std::numeric_limits<double>::quiet_NaN()};
  // The estimated size of the friction relative to the config's (model/friction.hpp); NaN: 1.
  double friction_scale{std::numeric_limits<double>::quiet_NaN()};
  // The estimated command delay, stated and learnt [ticks, fractional]; NaN: the config's.
  double command_delay{std::numeric_limits<double>::quiet_NaN()};
  // The std of that estimate [ticks]; NaN: the delay is taken as known (no hedge against it).
  double command_delay_std{std::numeric_limits<double>::quiet_NaN()};
  double r{};                     // reference now, r[k]
  std::span<const double> preview;// r[k+1 .. k+N], N = preview_length()
  double u_prev[2]{};             // the commands applied over the last tick
  bool measurement_valid{true};   // false while the supervisor bridges a missing sample
};

enum class ControlStatus : std::uint8_t {
  kOk = 0,
  kIterationCap = 1,   // the QP hit its cap; its best feasible iterate was used
  kFallback = 2,       // the QP failed; the documented fallback was used
  kFault = 3,          // no usable command: the supervisor stops
};
const char* ToString(ControlStatus s) noexcept;

struct ControlOutput {
  double u[2]{};
  ControlStatus status{ControlStatus::kOk};
  std::uint8_t qp_status{};      // backend QpStatus as a number (0 solved), 0 for non-QP controllers
  int qp_iterations{};
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string_view name() const noexcept = 0;
  /// How many future reference samples Compute() reads.
  virtual int preview_length() const noexcept { return 0; }
  /// Whether the estimator should subtract the friction model (the controller compensates it).
  virtual bool uses_friction_model() const noexcept { return false; }
  virtual void Reset(double y0) noexcept = 0;
  virtual ControlOutput Compute(const ControlInput& in) noexcept = 0;
};

}  // namespace rigmpc
