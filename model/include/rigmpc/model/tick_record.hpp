#pragma once
// One row of the run log (docs/design.md, "Run log": t,r,y,y_hat,d_hat,u1,u2,brake,solve_us,...).

#include <cstdint>
#include <limits>

namespace rigmpc {

struct TickRecord {
  double t{};          // scenario time [s]
  double r{};          // reference [V]
  double y{};          // measured speed [V] (NaN when the sample was missing or invalid)
  double y_hat{};      // estimated speed [V]
  double d_hat{};      // estimated disturbance [motor-1 command V]
  double u1{};         // commands written [V]
  double u2{};
  double brake{};      // brake command written [V]
  double solve_us{};   // controller compute time [us]
  double late_us{};    // wake-up lateness of the tick [us]
  double y_true{std::numeric_limits<double>::quiet_NaN()};  // the emulator's true speed when known, else NaN
  // What the estimator has learnt of the rig by this tick (NaN in a log that lacks the columns).
  double delay_hat{std::numeric_limits<double>::quiet_NaN()};           // command delay, stated + learnt [ticks]
  double shaft_fraction_hat{std::numeric_limits<double>::quiet_NaN()};  // of the friction on the shaft (0 per drive)
  double friction_size_hat{std::numeric_limits<double>::quiet_NaN()};   // of the config's friction
  int qp_iter{};
  std::uint8_t qp_status{};
  std::uint8_t control_status{};
  std::uint8_t sample_status{};   // SampleStatus
  std::uint8_t supervisor_state{};// 0 running, 1 bridging, 2 stopping
};

}  // namespace rigmpc
