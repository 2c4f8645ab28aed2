#include "rigmpc/control/mpc_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rigmpc {

MpcForm::MpcForm(const PlantConfig& plant, const MpcConfig& config)
    : form_(config.formulation == MpcFormulation::kSparse
                ? std::variant<CondensedMpc, SparseMpc>(std::in_place_type<SparseMpc>, plant, config)
                : std::variant<CondensedMpc, SparseMpc>(std::in_place_type<CondensedMpc>, plant, config)) {}

void MpcForm::Reset(double x0) noexcept {
  std::visit([x0](auto& m) { m.Reset(x0); }, form_);
}

const MpcStep& MpcForm::Solve(double x0, double d, std::span<const double> r, const double v_prev[2]) noexcept {
  return std::visit([&](auto& m) -> const MpcStep& { return m.Solve(x0, d, r, v_prev); }, form_);
}

void MpcForm::set_input_range(int i, double lo, double hi) noexcept {
  std::visit([=](auto& m) { m.set_input_range(i, lo, hi); }, form_);
}

int MpcForm::horizon() const noexcept {
  return std::visit([](const auto& m) { return m.horizon(); }, form_);
}

const MpcConfig& MpcForm::config() const noexcept {
  return std::visit([](const auto& m) -> const MpcConfig& { return m.config(); }, form_);
}

MpcController::MpcController(const PlantConfig& plant, const MpcConfig& config)
    : mpc_(plant, config), friction_(plant, config.friction_smoothing) {
  stated_delay_ = delay_ = std::clamp(plant.command_delay_ticks, 0, kMaxCommandDelayTicks);
  for (Region r : {Region::kPositive, Region::kNegative})
    models_[static_cast<std::size_t>(r)] = Discretize(CombinedModel(plant, r), plant.ts);
  for (int i = 0; i < 2; ++i) {
    limits_.u_min[i] = plant.motors[static_cast<std::size_t>(i)].command_min;
    limits_.u_max[i] = plant.motors[static_cast<std::size_t>(i)].command_max;
  }
}

void MpcController::Reset(double y0) noexcept {
  mpc_.Reset(y0);
  last_v_[0] = last_v_[1] = 0.0;
  friction_side_ = y0 < 0 ? -1.0 : 1.0;
  for (auto& v : written_) v = {0.0, 0.0};
  written_head_ = 0;
  delay_ = stated_delay_;
}

const std::array<double, 2>& MpcController::Written(int ago) const noexcept {
  return written_[static_cast<std::size_t>((written_head_ - (ago - 1) + kHistory) % kHistory)];
}

double MpcController::PredictThroughDelay(double y_hat, double d) const noexcept {
  return PredictThrough(delay_, 1, y_hat, d);
}

double MpcController::PredictThrough(int oldest, int newest, double y_hat, double d) const noexcept {
  // The drives apply the command written `oldest` ticks ago over this tick, then the newer ones.
  double x = y_hat;
  for (int ago = oldest; ago >= newest; --ago) {
    const auto& v = Written(ago);
    const DiscreteScalarModel& m = models_[static_cast<std::size_t>(RegionOf(x))];
    x = m.Ad * x + m.Bd(0) * (v[0] + d) + m.Bd(1) * v[1];
  }
  return x;
}

void MpcController::FollowDelay(double estimate) noexcept {
  const double lo = 0.0, hi = stated_delay_ + kMaxUnstatedDelayTicks;
  const double e = std::clamp(estimate, lo, hi);
  if (std::abs(e - delay_) > 0.5 + kDelayHysteresis) delay_ = static_cast<int>(std::lround(e));
}

double MpcController::Motion(double w, const ControlInput& in, std::span<const double> preview) noexcept {
  // Near rest the estimate's sign is noise, and a friction taken against it would push the shaft
  // whichever way the noise points (positive feedback): there the friction opposes the motion that
  // the end of the preview asks for, or none for a standstill.
  constexpr double kRest = 3.0 * FrictionModel::kMotionSignBand;
  if (std::abs(w) >= kRest) return w;
  const double goal = preview.empty() ? in.r : preview.back();
  return std::abs(goal) >= kRest ? std::copysign(kRest, goal) : 0.0;
}

void MpcController::ApplyFriction(double f, double k) noexcept {
  // The QP's box was built for the friction model's fraction (plant.friction) and size and follows
  // them since.
  const double f_before = friction_.shaft_fraction(), k_before = friction_.friction_scale();
  if (std::isfinite(f)) friction_.set_shaft_fraction(f);
  if (std::isfinite(k)) friction_.set_friction_scale(k);
  if ((friction_.shaft_fraction() == f_before && friction_.friction_scale() == k_before) ||
      !mpc_.config().friction_feedforward)
    return;
  for (int i = 0; i < 2; ++i) {
    const auto [lo, hi] = friction_.EffectiveRange(i, limits_.u_min[i], limits_.u_max[i]);
    mpc_.set_input_range(i, lo, hi);
  }
}

double MpcController::LateStart(const ControlInput& in, double d) const noexcept {
  // A tick later than the delay predicted through is still plausible while it is within
  // kHedgeSigmas std of the learnt estimate: the speed such a plant reaches over the QP's stage 0,
  // once the commands written delay_ + 1 .. 1 ticks ago are applied.
  const bool plausible = std::isfinite(in.command_delay) && std::isfinite(in.command_delay_std) &&
                         delay_ + 1 - in.command_delay < kHedgeSigmas * in.command_delay_std;
  return plausible ? PredictThrough(delay_ + 1, 1, in.y_hat, d) : std::numeric_limits<double>::quiet_NaN();
}

ControlOutput MpcController::Compute(const ControlInput& in) noexcept {
  ApplyFriction(in.shaft_fraction, in.friction_scale);
  if (std::isfinite(in.command_delay)) FollowDelay(in.command_delay);
  // The part of the preview the QP's stages see: delay_ ticks on, horizon long.
  const std::size_t skip = std::min(static_cast<std::size_t>(delay_), in.preview.size() > 0 ? in.preview.size() - 1 : 0);
  const std::span<const double> preview =
      in.preview.subspan(skip, std::min(in.preview.size() - skip, static_cast<std::size_t>(mpc_.horizon())));
  // How much of the friction compensation to apply: all of it unless the target is a standstill.
  double engage = 1.0;
  if (const double band = mpc_.config().friction_standstill_band; band > 0) {
    double reach = std::abs(in.y_hat);
    for (double r : preview) reach = std::max(reach, std::abs(r));
    engage = std::min(reach / band, 1.0);
  }
  // The shaft's part of the friction joins the disturbance (the QP works in the blended map).
  // It acts against the motion of the ticks the command reaches: past the delay.
  const auto disturbance_at = [&](double w) {
    const bool ff = mpc_.config().friction_feedforward;
    return in.d_hat - (ff ? engage * friction_.MotionFriction(Motion(w, in, preview)) : 0.0);
  };
  const double d_now = disturbance_at(in.y_hat);
  double d = d_now;
  double x0 = in.y_hat;
  if (delay_ > 0) {
    x0 = PredictThroughDelay(in.y_hat, d);
    d = disturbance_at(x0);
  }
  CondensedMpc* condensed = mpc_.condensed();
  if (condensed && mpc_.config().delay_hedge_margin > 0) condensed->set_late_start(LateStart(in, d_now));
  const MpcStep& step = mpc_.Solve(x0, d, preview, last_v_);
  last_step_ = &step;
  // Motor 1's side: it changes once the push is past the band and the smoothing the other way, where
  // both sides' inverses are at the full dead zone.
  const MpcConfig& cfg = mpc_.config();
  const double push1 = step.v[0];
  const double dead_zone = friction_.friction_scale() * friction_.dead_zone(0, friction_side_);
  const double band = cfg.friction_uncertainty * dead_zone;
  const double turn = band + 3.0 * cfg.friction_smoothing;
  if (friction_side_ > 0 && push1 < -turn) friction_side_ = -1.0;
  if (friction_side_ < 0 && push1 > turn) friction_side_ = 1.0;
  ControlOutput out;
  for (int i = 0; i < 2; ++i) {
    const double v = step.v[i];
    last_v_[i] = v;
    // Motor 1's inverse is taken on its side (with the hysteresis band), motor 2's at v2.
    const double push = i == 0 ? push1 + friction_side_ * band : v;
    double u = mpc_.config().friction_feedforward ? v + engage * (friction_.Compensate(i, v, push, step.region) - v) : v;
    if (i == 1 && std::abs(v) < mpc_.config().motor2_threshold) u = 0.0;
    out.u[i] = std::clamp(u, limits_.u_min[i], limits_.u_max[i]);
  }
  written_head_ = (written_head_ + 1) % kHistory;
  for (int i = 0; i < 2; ++i)
    written_[static_cast<std::size_t>(written_head_)][static_cast<std::size_t>(i)] =
        out.u[i] == 0.0 ? 0.0 : step.v[i];
  out.qp_status = static_cast<std::uint8_t>(step.qp.status);
  out.qp_iterations = step.qp.iterations;
  out.status = step.fallback ? ControlStatus::kFallback
               : step.qp.status == QpStatus::kMaxIterations ? ControlStatus::kIterationCap
                                                            : ControlStatus::kOk;
  if (!std::isfinite(out.u[0]) || !std::isfinite(out.u[1])) out.status = ControlStatus::kFault;
  return out;
}

}  // namespace rigmpc
