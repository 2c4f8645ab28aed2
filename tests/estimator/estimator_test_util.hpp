#pragma once
// Shared set-up of the estimator tests: the shipped configs, an open-loop emulator run, and the
// "true" disturbance of the emulator in d's units.
#include <cmath>
#include <string>
#include <vector>

#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::test {

inline PlantConfig ShippedPlant() { return LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml").plant; }
inline EstimatorConfig ShippedEstimator() {
  return ParseEstimatorConfig(LoadRigConfig(RIGMPC_SOURCE_DIR "/config/rig.yaml").root["estimator"]);
}
/// The shipped estimator as the MPC runs it: commands through the friction model.
inline EstimatorConfig ShippedEstimatorWithFrictionModel() {
  EstimatorConfig c = ShippedEstimator();
  c.friction_model = true;
  return c;
}
inline EmulatorConfig ShippedEmulator() { return LoadEmulatorConfig(RIGMPC_SOURCE_DIR "/config/emulator.yaml"); }

/// The motor-1 command that holds speed w on the emulator with motor 2 off (bisection on its
/// static map DriveEffort(0, u, w) = w).
inline double HoldingCommand(const RigEmulator& emu, double w) {
  double lo = w >= 0 ? 0.0 : -2.5, hi = w >= 0 ? 2.5 : 0.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (emu.DriveEffort(0, mid, w) < w ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// The true disturbance in d's units over one tick: the d that makes the estimator's region model
/// reproduce the emulator's true speed step, w[k+1] = Ad w[k] + Bd1 (u1 + d) + Bd2 u2. Its jump at
/// a brake step is the true brake effect (about -1.06 b: the emulator's brake effort gain_1 * b
/// acts through its shaft pole 1/tau, the model's d through B1 = A01 / tau1).
inline double TrueDisturbance(const DiscreteScalarModel& m, double w_before, double w_after, double u1,
                              double u2) {
  return (w_after - m.Ad * w_before - m.Bd(1) * u2) / m.Bd(0) - u1;
}

struct OpenLoopTrace {
  std::vector<double> w, y, w_hat, d_hat, d_true, angle, angle_hat;
};

/// Runs the emulator open loop from speed w0 at the command that holds it, with a brake step of b
/// at tick k_brake (none if < 0), for `ticks` ticks; the estimator starts from the first sample
/// with d = 0. With `fuse` the estimator also gets the position sensors.
inline OpenLoopTrace RunOpenLoop(const PlantConfig& plant, const EmulatorConfig& ec, const EstimatorConfig& c,
                                 double w0, double b, int k_brake, int ticks) {
  RigEmulator emu(ec, plant.ts);
  SpeedEstimator est(plant, c);
  emu.SetSpeed(w0);
  RigCommand cmd{HoldingCommand(emu, w0), 0.0, 0.0, true};
  est.Reset(emu.Measure().speed, 0.0);
  double angle0 = 0.0;  // the estimator's angle counts from its first position sample
  OpenLoopTrace tr;
  for (int k = 0; k < ticks; ++k) {
    if (k_brake >= 0 && k >= k_brake) cmd.brake = b;
    const double w_before = emu.speed();
    emu.Step(cmd);
    const RigMeasurement m = emu.Measure();
    EstimatorSample s;
    s.speed = m.speed;
    s.speed_valid = true;
    s.t = m.t;
    s.position_valid = true;
    s.pos1 = m.pos1;
    s.pos2 = m.pos2;
    est.Update(s, cmd.u1, cmd.u2);
    if (k == 0) angle0 = emu.angle();
    tr.w.push_back(emu.speed());
    tr.y.push_back(m.speed);
    tr.w_hat.push_back(est.speed());
    tr.d_hat.push_back(est.disturbance());
    tr.d_true.push_back(TrueDisturbance(est.model(RegionOf(w_before)), w_before, emu.speed(), cmd.u1, cmd.u2));
    tr.angle.push_back(emu.angle() - angle0);
    tr.angle_hat.push_back(est.angle());
  }
  return tr;
}

inline double Rms(const std::vector<double>& a, const std::vector<double>& b, std::size_t from, std::size_t to) {
  double s = 0;
  for (std::size_t i = from; i < to; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s / static_cast<double>(to - from));
}

/// Seconds from the brake onset (tick k_brake) until |d_hat - d_true| stays within 5 % of the
/// brake effect (the jump of d_true) up to the end of `d_hat`; d_hat[k] is the estimate after the
/// sample at the end of tick k, i.e. at time (k + 1) Ts.
inline double Time95(const std::vector<double>& d_hat, const std::vector<double>& d_true, int k_brake,
                     double ts) {
  const double effect = d_true[static_cast<std::size_t>(k_brake)] - d_true[static_cast<std::size_t>(k_brake - 1)];
  std::size_t last_bad = static_cast<std::size_t>(k_brake) - 1;
  for (std::size_t k = static_cast<std::size_t>(k_brake); k < d_hat.size(); ++k)
    if (std::abs(d_hat[k] - d_true[k]) > 0.05 * std::abs(effect)) last_bad = k;
  return static_cast<double>(last_bad + 2 - static_cast<std::size_t>(k_brake)) * ts;
}

}  // namespace rigmpc::test
