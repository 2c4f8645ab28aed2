// The emulator's calibration (docs/identify.md) as a reproducible procedure: fits
// config/emulator.yaml's drive and shaft parameters so that the report's identification
// experiments, run on the emulator, return the report's table. Run it with
//   build/tools/rigmpc_calibrate_emulator [--from FILE.yaml] [--iterations N]
// (N = 0 prints the residuals of the starting point only) and copy the printed block into
// config/emulator.yaml. The targets:
// - G1+, G1-, G2+, G2- from the report's step experiments: A0, tau, operating speed;
// - section 1.4's validation (1.2 V, -0.05 V step on motor 1): A0 = 30 with the same pole;
// - motor 1 alone saturates at +-6.5 V (figure 1.1), both motors together near 7.0 V;
// - a mild pull of the shaft's time constants towards the report's range and of the gain rises
//   towards zero, so that the solution stays a plausible rig rather than an extreme one.
#include <Eigen/Dense>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <vector>

#include "identify_helpers.hpp"

namespace rigmpc::test {
namespace {

constexpr int kParams = 26;

EmulatorConfig Apply(const Eigen::VectorXd& p, EmulatorConfig c) {
  int i = 0;
  for (auto& d : c.drives) {
    d.gain_positive = p(i++);
    d.gain_negative = p(i++);
    d.dead_zone_positive = p(i++);
    d.dead_zone_negative = p(i++);
    d.gain_rise_positive = p(i++);
    d.gain_rise_negative = p(i++);
    d.boost_positive = p(i++);
    d.boost_negative = p(i++);
    d.boost_knee = p(i++);
    d.boost_sharpness = p(i++);
  }
  c.tau_positive = p(i++);
  c.tau_negative = p(i++);
  c.saturation_stiffness = p(i++);
  c.saturation_speed = p(i++);
  c.saturation_sharpness = p(i++);
  c.quadratic_drag = p(i++);
  return c;
}

Eigen::VectorXd Extract(const EmulatorConfig& c) {
  Eigen::VectorXd p(kParams);
  int i = 0;
  for (const auto& d : c.drives) {
    p(i++) = d.gain_positive;
    p(i++) = d.gain_negative;
    p(i++) = d.dead_zone_positive;
    p(i++) = d.dead_zone_negative;
    p(i++) = d.gain_rise_positive;
    p(i++) = d.gain_rise_negative;
    p(i++) = d.boost_positive;
    p(i++) = d.boost_negative;
    p(i++) = d.boost_knee;
    p(i++) = d.boost_sharpness;
  }
  p(i++) = c.tau_positive;
  p(i++) = c.tau_negative;
  p(i++) = c.saturation_stiffness;
  p(i++) = c.saturation_speed;
  p(i++) = c.saturation_sharpness;
  p(i++) = c.quadratic_drag;
  return p;
}

// How far v lies outside [lo, hi] (zero inside): a one-sided target.
double Outside(double v, double lo, double hi) { return v < lo ? v - lo : (v > hi ? v - hi : 0.0); }

// Time from -6 V to +6 V with the commands held, interpolated between ticks (smooth in the parameters).
double CrossingTime(const EmulatorConfig& cfg, double u1, double u2) {
  RigEmulator emu(cfg, 0.005);
  emu.SetSpeed(-6.0);
  double prev = -6.0;
  for (int k = 1; k <= 400; ++k) {
    emu.Step({u1, u2, 0.0, true});
    if (emu.speed() >= 6.0) return 0.005 * (k - 1 + (6.0 - prev) / (emu.speed() - prev));
    prev = emu.speed();
  }
  return 2.0;
}

Eigen::VectorXd Residuals(const EmulatorConfig& cfg, bool print) {
  const PlantConfig report = ReportPlantConfig();
  const std::array<FirstOrderModel, 4> want{report.motors[0].positive, report.motors[0].negative,
                                            report.motors[1].positive, report.motors[1].negative};
  std::vector<double> r;
  const auto experiments = ReportStepExperiments();
  for (std::size_t m = 0; m < 4; ++m) {
    IdentifiedStep s;
    try {
      s = RunOnEmulator(cfg, experiments[m]);
    } catch (const std::exception&) {
      s.model = want[m];
      s.model.op_speed = 0;  // no operating point: a large residual, keep going
    }
    r.push_back(1.5 * (s.model.A0 - want[m].A0) / want[m].A0);
    r.push_back((s.model.tau - want[m].tau) / want[m].tau);
    r.push_back(2.0 * (s.model.op_speed - want[m].op_speed) / std::abs(want[m].op_speed));
    if (print)
      std::printf("%s A0 %.3f (%.3f) tau %.3f (%.3f) op_speed %.3f (%.3f) r2 %.5f dz %.4f\n", want[m].name.c_str(),
                  s.model.A0, want[m].A0, s.model.tau, want[m].tau, s.model.op_speed, want[m].op_speed, s.fit.r2,
                  s.implied_dead_zone());
  }
  try {
    const IdentifiedStep v = RunOnEmulator(cfg, ReportValidationExperiment());
    r.push_back(1.0 * (v.model.A0 - 30.0) / 30.0);
    r.push_back(0.5 * (v.model.tau - 1.915) / 1.915);
    if (print) std::printf("validation A0 %.3f (30) tau %.3f op_speed %.3f\n", v.model.A0, v.model.tau, v.model.op_speed);
  } catch (const std::exception&) {
    r.push_back(1.0);
    r.push_back(1.0);
  }
  if (print) {
    // Motor 1's small-signal gain near OP1+ (a 0.01 V change of 1.13 V, from motion), printed only:
    // pulling it towards G1+'s 24.88 costs the validation's gain and did not help the MPC's steps.
    const auto from_motion = [&](double u) {
      RigEmulator emu(cfg, 0.005);
      for (int k = 0; k < 600; ++k) emu.Step(RigCommand{2.0, 0.0, 0.0, true});
      for (int k = 0; k < 4000; ++k) emu.Step(RigCommand{u, 0.0, 0.0, true});
      return emu.speed();
    };
    const double local = (from_motion(1.135) - from_motion(1.125)) / 0.01;
    std::printf("motor 1 small-signal gain at 1.13 V: %.2f (24.88)\n", local);
  }
  {
    // The MPC's steps (tests/mpc_closed_loop) accelerate with motor 1 at its limit on G1+'s model:
    // its push at 2.5 V near OP1+ stays at least what it was before the command map (31.8 V).
    const RigEmulator emu(cfg, 0.005);
    const double push = emu.DriveEffort(0, 2.5, 2.15);
    r.push_back(2.0 * std::min(push - 31.8, 0.0) / 31.8);
    if (print) std::printf("motor 1 push at 2.5 V, 2.15 V: %.2f (>= 31.8)\n", push);
  }
  for (double u : {2.5, -2.5}) {
    const double w = SteadySpeed(cfg, 1, u);
    r.push_back(2.0 * (std::abs(w) - 6.5) / 6.5);
    if (print) std::printf("motor 1 at %+.1f V: %.3f V; motor 2: %.3f V\n", u, w, SteadySpeed(cfg, 2, u));
  }
  {
    // Both motors together saturate a little higher (each has its own headroom), near 7.0 V: below
    // the supervisor's 7.5 V overspeed.
    RigEmulator emu(cfg, 0.005);
    for (int k = 0; k < 3000; ++k) emu.Step(RigCommand{2.5, 2.5, 0.0, true});
    r.push_back(3.0 * Outside(emu.speed(), 6.7, 7.0) / 7.0);
    if (print) std::printf("both motors at +2.5 V: %.3f V\n", emu.speed());
  }
  // R1 against R5 (docs/design.md, "Requirements"): both motors at 2.5 V take -6 V to +6 V well under
  // 0.5 s (about 0.3 s), motor 1 alone cannot (0.6 - 0.7 s, pulled mildly towards 0.65 s).
  const double both = CrossingTime(cfg, 2.5, 2.5), alone = CrossingTime(cfg, 2.5, 0.0);
  r.push_back(Outside(both, 0.28, 0.32) / 0.3);
  r.push_back(Outside(alone, 0.6, 0.7) / 0.65);
  r.push_back(0.3 * (alone - 0.65) / 0.65);
  if (print) std::printf("-6 V to +6 V: both motors %.3f s, motor 1 alone %.3f s\n", both, alone);
  // The shaft's time constants near the report's (the command boost leaves the pole alone).
  r.push_back(0.1 * (cfg.tau_positive - 1.9) / 1.9);
  r.push_back(0.1 * (cfg.tau_negative - 1.9) / 1.9);
  for (const auto& d : cfg.drives) {
    r.push_back(0.05 * d.gain_rise_positive);
    r.push_back(0.05 * d.gain_rise_negative);
    // The command boost is used only where it pays; its knee and sharpness stay near 0.15 V and 4.
    r.push_back(0.05 * d.boost_positive);
    r.push_back(0.05 * d.boost_negative);
    r.push_back(0.02 * (d.boost_knee - 0.15) / 0.15);
    r.push_back(0.02 * (d.boost_sharpness - 4.0) / 4.0);
  }
  return Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
}

void Calibrate(const char* from, int max_iterations) {
  EmulatorConfig base = from ? LoadEmulatorConfig(from) : RepoEmulatorConfig();
  base.tach_noise_std = 0;
  base.tach_quantum = 0;
  base.position_noise_counts = 0;
  Eigen::VectorXd p = Extract(base);
  Eigen::VectorXd lo(kParams), hi(kParams);
  for (int d = 0; d < 2; ++d) {
    lo.segment(10 * d, 10) << 5, 5, 0.5, 0.5, -0.3, -0.3, 0.0, 0.0, 0.03, 1.0;
    hi.segment(10 * d, 10) << 60, 60, 1.3, 1.3, 0.5, 0.5, 3.0, 3.0, 1.0, 30.0;
  }
  lo.tail(6) << 0.8, 0.8, 25.0, 6.55, 3.0, 0.0;
  hi.tail(6) << 3.0, 3.0, 200.0, 12.0, 20.0, 0.5;
  p = p.cwiseMax(lo).cwiseMin(hi);
  Eigen::VectorXd r = Residuals(Apply(p, base), true);
  double cost = r.squaredNorm();
  double lambda = 1e-2;
  for (int it = 0; it < max_iterations && cost > 1e-8; ++it) {
    Eigen::MatrixXd J(r.size(), kParams);
    for (int j = 0; j < kParams; ++j) {
      Eigen::VectorXd q = p;
      const double h = 1e-4 * std::max(std::abs(p(j)), 0.05);
      q(j) += h;
      J.col(j) = (Residuals(Apply(q, base), false) - r) / h;
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Eigen::MatrixXd M = JtJ;
      M.diagonal() += lambda * (JtJ.diagonal().array() + 1e-9).matrix();
      const Eigen::VectorXd q = (p - M.ldlt().solve(g)).cwiseMax(lo).cwiseMin(hi);
      const Eigen::VectorXd rq = Residuals(Apply(q, base), false);
      if (rq.squaredNorm() < cost) {
        p = q;
        r = rq;
        cost = rq.squaredNorm();
        lambda = std::max(lambda / 3, 1e-7);
        improved = true;
      } else {
        lambda *= 5;
      }
    }
    std::printf("iteration %d cost %.3e lambda %.1e\n", it, cost, lambda);
    std::fflush(stdout);
    if (!improved) break;
  }
  const EmulatorConfig c = Apply(p, base);
  r = Residuals(c, true);
  std::printf("cost %.3e; residuals:", r.squaredNorm());
  for (Eigen::Index k = 0; k < r.size(); ++k) std::printf(" %.4f", r(k));
  std::printf("\n");
  std::printf("  shaft: tau_positive %.4f tau_negative %.4f quadratic_drag %.5f\n", c.tau_positive, c.tau_negative,
              c.quadratic_drag);
  std::printf("  saturation: speed %.4f stiffness %.4f sharpness %.4f\n", c.saturation_speed,
              c.saturation_stiffness, c.saturation_sharpness);
  for (const auto& d : c.drives)
    std::printf("    - {gain_positive: %.3f, gain_negative: %.3f, reference_speed_positive: %.3f, "
                "reference_speed_negative: %.3f,\n       dead_zone_positive: %.4f, dead_zone_negative: %.4f, "
                "gain_rise_positive: %.4f, gain_rise_negative: %.4f,\n       boost_positive: %.4f, boost_negative: %.4f,\n       boost_knee: %.4f, "
                "boost_sharpness: %.3f}\n",
                d.gain_positive, d.gain_negative, d.reference_speed_positive, d.reference_speed_negative,
                d.dead_zone_positive, d.dead_zone_negative, d.gain_rise_positive, d.gain_rise_negative, d.boost_positive, d.boost_negative,
                d.boost_knee, d.boost_sharpness);
}

}  // namespace
}  // namespace rigmpc::test

int main(int argc, char** argv) {
  const char* from = nullptr;
  int iterations = 30;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--from") == 0 && i + 1 < argc) from = argv[++i];
    else if (std::strcmp(argv[i], "--iterations") == 0 && i + 1 < argc) iterations = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--from EMULATOR.yaml] [--iterations N]\n", argv[0]);
      return 2;
    }
  }
  try {
    rigmpc::test::Calibrate(from, iterations);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "calibrate_emulator: %s\n", e.what());
    return 1;
  }
  return 0;
}
