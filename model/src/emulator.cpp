#include "rigmpc/model/emulator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rigmpc {
namespace {

double Sign(double x) noexcept { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }

std::int16_t WrapCounts(double counts) noexcept {
  // Two's-complement wrap of the rounded count, as a 16-bit encoder register does.
  const double r = std::round(counts);
  const double m = std::fmod(r, 65536.0);
  const auto u = static_cast<std::uint16_t>(static_cast<std::int64_t>(m < 0 ? m + 65536.0 : m));
  return static_cast<std::int16_t>(u);
}

}  // namespace

RigEmulator::RigEmulator(const EmulatorConfig& config, double ts) : cfg_(config), ts_(ts) {
  if (!(ts > 0)) throw std::invalid_argument("RigEmulator: ts must be > 0");
  if (cfg_.substeps < 1) throw std::invalid_argument("RigEmulator: substeps must be >= 1");
  if (cfg_.command_delay_ticks < 0 || cfg_.command_delay_ticks > kMaxDelayTicks)
    throw std::invalid_argument("RigEmulator: command_delay_ticks out of range");
  // Static friction: what motor 1 alone must push at rest to free the shaft, per direction (motor 1's
  // command map differs per sign, so that the breakaway is at +-breakaway_command; never below Coulomb).
  breakaway_effort_positive_ = std::max(DriveEffort(0, cfg_.breakaway_command, 0.0), cfg_.coulomb_effort);
  breakaway_effort_negative_ = std::max(-DriveEffort(0, -cfg_.breakaway_command, 0.0), cfg_.coulomb_effort);
  Reset();
}

void RigEmulator::Reset() { Reset(cfg_.seed); }

void RigEmulator::Reset(std::uint64_t seed) {
  t_ = 0;
  w_ = 0;
  angle_ = 0;
  stuck_ = true;
  delay_line_.fill(RigCommand{0, 0, 0, false});
  delay_head_ = 0;
  rng_.seed(seed);
  normal_.reset();
}

void RigEmulator::SetSpeed(double w) noexcept {
  w_ = w;
  stuck_ = (w == 0.0);
}

double RigEmulator::DriveEffort(int i, double u, double w) const noexcept {
  const DriveParams& d = cfg_.drives[static_cast<std::size_t>(i)];
  const double s = Sign(u);
  const double dead_zone = u >= 0 ? d.dead_zone_positive : d.dead_zone_negative;
  const double x = std::max(std::abs(u) - dead_zone, 0.0);
  if (x == 0.0) return 0.0;
  // The drive's command map: (1 + boost) times steeper just past the dead band, nominal above the knee.
  const double boost = u >= 0 ? d.boost_positive : d.boost_negative;
  const double excess =
      boost > 0.0 ? x + boost * x / std::pow(1.0 + std::pow(x / d.boost_knee, d.boost_sharpness), 1.0 / d.boost_sharpness)
                  : x;
  const bool positive = w >= 0;
  const double g0 = positive ? d.gain_positive : d.gain_negative;
  const double w_ref = positive ? d.reference_speed_positive : d.reference_speed_negative;
  const double rise = positive ? d.gain_rise_positive : d.gain_rise_negative;
  const double factor = std::clamp(1.0 + rise * (std::abs(w) - std::abs(w_ref)), 0.5, 2.0);
  const double demand = g0 * factor * excess;
  // Voltage headroom against the back-EMF in the direction of the push: the drive's current loop
  // runs out of voltage as the speed approaches saturation_speed; a smooth minimum of demand and
  // headroom, sharper for larger sharpness.
  const double headroom = cfg_.saturation_stiffness * (cfg_.saturation_speed - s * w);
  if (headroom <= 0.0) return 0.0;
  const double p = cfg_.saturation_sharpness;
  return s * demand / std::pow(1.0 + std::pow(demand / headroom, p), 1.0 / p);
}

double RigEmulator::BrakeEffort(double b, double w) const noexcept {
  const DriveParams& d = cfg_.drives[0];
  const double coulomb = cfg_.brake_scale * std::abs(b) * (w >= 0 ? d.gain_positive : d.gain_negative);
  if (cfg_.brake_law == BrakeLaw::kViscous) return coulomb * std::abs(w) / cfg_.brake_reference_speed;
  return coulomb;
}

double RigEmulator::Derivative(double w, double effort, double brake_effort) const noexcept {
  const double tau = w >= 0 ? cfg_.tau_positive : cfg_.tau_negative;
  return (-w - cfg_.quadratic_drag * w * std::abs(w) + effort - Sign(w) * (cfg_.coulomb_effort + brake_effort)) / tau;
}

void RigEmulator::Step(const RigCommand& cmd_in) noexcept {
  // Transport delay: the command applied now is the one written delay ticks ago.
  const int n = cfg_.command_delay_ticks + 1;
  delay_line_[static_cast<std::size_t>(delay_head_)] = cmd_in;
  const RigCommand& cmd = delay_line_[static_cast<std::size_t>((delay_head_ + 1) % n)];
  delay_head_ = (delay_head_ + 1) % n;

  const double u1 = cmd.enable && std::isfinite(cmd.u1) ? cmd.u1 : 0.0;
  const double u2 = cmd.enable && std::isfinite(cmd.u2) ? cmd.u2 : 0.0;
  const double b = std::isfinite(cmd.brake) ? cmd.brake : 0.0;
  const double h = ts_ / cfg_.substeps;
  for (int s = 0; s < cfg_.substeps; ++s) {
    if (stuck_) {
      const double net = DriveEffort(0, u1, 0.0) + DriveEffort(1, u2, 0.0);
      const double breakaway = net >= 0 ? breakaway_effort_positive_ : breakaway_effort_negative_;
      if (std::abs(net) <= breakaway + BrakeEffort(b, 0.0)) {
        t_ += h;
        continue;
      }
      stuck_ = false;
      // Leave rest in the direction of the net effort.
      w_ = 1e-9 * Sign(net);
    }
    // Heun's method on the smooth part; the sign of w is fixed within a sub-step.
    const double e0 = DriveEffort(0, u1, w_) + DriveEffort(1, u2, w_);
    const double k1 = Derivative(w_, e0, BrakeEffort(b, w_));
    const double w_pred = w_ + h * k1;
    double w_next;
    if (Sign(w_pred) != Sign(w_) && w_ != 0.0) {
      w_next = 0.0;  // a zero crossing ends at rest; breakaway decides what happens next
    } else {
      const double e1 = DriveEffort(0, u1, w_pred) + DriveEffort(1, u2, w_pred);
      const double k2 = Derivative(w_pred, e1, BrakeEffort(b, w_pred));
      w_next = w_ + 0.5 * h * (k1 + k2);
      if (Sign(w_next) != Sign(w_)) w_next = 0.0;
    }
    angle_ += 0.5 * h * (w_ + w_next);
    w_ = w_next;
    if (w_ == 0.0) stuck_ = true;
    t_ += h;
  }
}

RigMeasurement RigEmulator::Measure() noexcept {
  RigMeasurement m;
  m.t = t_;
  double y = w_ + cfg_.tach_noise_std * normal_(rng_);
  if (cfg_.tach_quantum > 0) y = std::round(y / cfg_.tach_quantum) * cfg_.tach_quantum;
  m.speed = y;
  const double counts = angle_ * cfg_.counts_per_volt_second;
  m.pos1 = WrapCounts(counts + cfg_.position_noise_counts * normal_(rng_));
  m.pos2 = WrapCounts(-counts + cfg_.position_noise_counts * normal_(rng_));  // mounted the other way
  return m;
}

}  // namespace rigmpc
