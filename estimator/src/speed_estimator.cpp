#include "rigmpc/estimator/speed_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "rigmpc/model/riccati.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("SpeedEstimator: " + what);
}

void Validate(const EstimatorConfig& c) {
  Require(c.measurement_std > 0 && std::isfinite(c.measurement_std), "measurement_std must be > 0");
  Require(c.speed_process_std >= 0 && std::isfinite(c.speed_process_std), "speed_process_std must be >= 0");
  Require(c.disturbance_process_std > 0 && std::isfinite(c.disturbance_process_std),
          "disturbance_process_std must be > 0");
  Require(c.outlier_sigmas >= 1.0 && c.outlier_sigmas <= 1000.0, "outlier_sigmas must be in [1, 1000]");
  Require(c.fault_after_rejections >= 1, "fault_after_rejections must be >= 1");
  Require(c.friction_smoothing > 0 && std::isfinite(c.friction_smoothing), "friction_smoothing must be > 0");
  Require(c.initial_speed_std > 0 && std::isfinite(c.initial_speed_std), "initial_speed_std must be > 0");
  Require(c.initial_disturbance_std > 0 && std::isfinite(c.initial_disturbance_std),
          "initial_disturbance_std must be > 0");
  Require(c.region_blend >= 0 && c.region_blend <= 1.0, "region_blend must be in [0, 1]");
  Require(c.input_uncertainty_std >= 0 && c.input_uncertainty_std <= 5.0, "input_uncertainty_std must be in [0, 5]");
  Require(c.friction_structure_std >= 0 && c.friction_structure_std <= 1.0, "friction_structure_std must be in [0, 1]");
  Require(c.friction_size_std >= 0 && c.friction_size_std <= 1.0, "friction_size_std must be in [0, 1]");
  Require(c.disturbance_trend_gain >= 0 && c.disturbance_trend_gain <= 0.2, "disturbance_trend_gain must be in [0, 0.2]");
  Require(c.friction_structure_process_std >= 0 && c.friction_structure_process_std <= 0.1,
          "friction_structure_process_std must be in [0, 0.1]");
  Require(c.change_threshold >= 0 && c.change_threshold <= 1000.0, "change_threshold must be in [0, 1000]");
  Require(c.change_window >= 1 && c.change_window <= kMaxChangeWindow,
          "change_window must be in [1, " + std::to_string(kMaxChangeWindow) + "]");
  Require(c.command_delay_std >= 0 && c.command_delay_std <= kMaxUnstatedDelayTicks,
          "command_delay_std must be in [0, " + std::to_string(kMaxUnstatedDelayTicks) + "]");
  Require(c.command_delay_process_std >= 0 && c.command_delay_process_std <= 0.1,
          "command_delay_process_std must be in [0, 0.1]");
  const PositionFusionConfig& p = c.position;
  Require(p.counts_per_volt_second > 0 && std::isfinite(p.counts_per_volt_second),
          "position.counts_per_volt_second must be > 0");
  Require(p.noise_counts > 0 && std::isfinite(p.noise_counts), "position.noise_counts must be > 0");
  for (double s : p.signs) Require(s == 1.0 || s == -1.0, "position.signs must be 1 or -1");
}

}  // namespace

KalmanDesign DesignKalman(const PlantConfig& plant, const EstimatorConfig& config, Region region) {
  Validate(config);
  const ScalarModel m = CombinedModel(plant, region);
  const bool fused = config.position.enabled;
  const Eigen::Index n = fused ? 3 : 2, w = fused ? 1 : 0, d = w + 1;
  // Continuous augmented model: d enters like motor 1's command; theta' = w.
  Eigen::MatrixXd Ac = Eigen::MatrixXd::Zero(n, n), Bc = Eigen::MatrixXd::Zero(n, 2);
  Ac(w, w) = m.a;
  Ac(w, d) = m.B(0);
  if (fused) Ac(0, w) = 1.0;
  Bc.row(w) = m.B;
  KalmanDesign k;
  std::tie(k.A, k.Bu) = DiscretizeZoh(Ac, Bc, plant.ts);
  const Eigen::Index meas = fused ? 3 : 1;
  k.C = Eigen::MatrixXd::Zero(meas, n);
  k.C(0, w) = 1.0;
  k.V = Eigen::MatrixXd::Zero(meas, meas);
  k.V(0, 0) = config.measurement_std * config.measurement_std;
  if (fused) {
    k.C(1, 0) = k.C(2, 0) = 1.0;
    const double rp = config.position.noise_counts / config.position.counts_per_volt_second;
    k.V(1, 1) = k.V(2, 2) = rp * rp;
  }
  k.W = Eigen::MatrixXd::Zero(n, n);
  k.W(w, w) = config.speed_process_std * config.speed_process_std;
  k.W(d, d) = config.disturbance_process_std * config.disturbance_process_std;
  const KalmanGain g = SteadyStateKalman(k.A, k.C, k.W, k.V);
  k.P = g.P;
  k.L = g.L;
  k.innovation_std = (k.C * k.P * k.C.transpose() + k.V).diagonal().cwiseSqrt();
  return k;
}

SpeedEstimator::RegionData SpeedEstimator::MakeRegion(const PlantConfig& plant, const EstimatorConfig& config,
                                                      Region r, int n) {
  const int off = n == 3 ? 0 : 1;  // design state i is state i + off here
  RegionData rd;
  rd.model = Discretize(CombinedModel(plant, r), plant.ts);
  const KalmanDesign k = DesignKalman(plant, config, r);
  rd.A = Mat3::Zero();
  rd.A.bottomRightCorner(n, n) = k.A;
  rd.Bu.bottomRows(n) = k.Bu;
  rd.L.setZero();
  rd.L.block(off, 0, n, k.L.cols()) = k.L;
  const Eigen::MatrixXd P_post = (Eigen::MatrixXd::Identity(n, n) - k.L * k.C) * k.P;
  rd.P_post.setZero();
  rd.P_post.bottomRightCorner(n, n) = 0.5 * (P_post + P_post.transpose());
  rd.tach_gain << rd.L(kW, 0), rd.L(kD, 0);
  rd.tach_innovation_std = k.innovation_std(0);
  if (n == 2) {
    // A unit step of d, then the filter's predictions and updates: what each innovation is and what
    // error it leaves (the step detector's signature).
    Eigen::Vector2d e(0.0, 1.0);
    for (std::size_t j = 0; j < kMaxChangeWindow; ++j) {
      e = k.A * e;
      const double g = e(0);
      e -= k.L.col(0) * g;
      rd.step.innovation[j] = g;
      rd.step.error[j] = {e(0), e(1)};
    }
  }
  return rd;
}

SpeedEstimator::SpeedEstimator(const PlantConfig& plant, const EstimatorConfig& config)
    : cfg_(config), friction_(plant, config.friction_smoothing) {
  Validate(cfg_);
  n_ = cfg_.position.enabled ? 3 : 2;
  delay_ = std::clamp(plant.command_delay_ticks, 0, kMaxCommandDelayTicks);
  ts_ = plant.ts;
  double uncertain_var = 0.0;
  for (Region r : {Region::kPositive, Region::kNegative}) {
    regions_[Index(r)] = MakeRegion(plant, cfg_, r, n_);
    // The uncertain input: its effective command off by input_uncertainty_std, through motor 1's Bd.
    EstimatorConfig uc = cfg_;
    uc.speed_process_std = std::hypot(cfg_.speed_process_std, regions_[Index(r)].model.Bd(0) * cfg_.input_uncertainty_std);
    uncertain_[Index(r)] = MakeRegion(plant, uc, r, n_);
    uncertain_var = std::max(uncertain_var, uc.speed_process_std * uc.speed_process_std);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    u_lo_[i] = plant.motors[i].command_min;
    u_hi_[i] = plant.motors[i].command_max;
  }
  W_.setZero();
  W_(kW, kW) = cfg_.speed_process_std * cfg_.speed_process_std;
  W_(kD, kD) = cfg_.disturbance_process_std * cfg_.disturbance_process_std;
  W_uncertain_ = W_;
  W_uncertain_(kW, kW) = uncertain_var;
  const double rp = cfg_.position.noise_counts / cfg_.position.counts_per_volt_second;
  r2_ << cfg_.measurement_std * cfg_.measurement_std, rp * rp, rp * rp;
  P0_.setZero();
  P0_(kW, kW) = cfg_.initial_speed_std * cfg_.initial_speed_std;
  P0_(kD, kD) = cfg_.initial_disturbance_std * cfg_.initial_disturbance_std;
  shaft_fraction_prior_ = friction_.shaft_fraction();
  Reset(0.0, 0.0);
}

bool SpeedEstimator::InputUncertain(double u1, double u2, double v1, double v2, bool stepped) const noexcept {
  constexpr double kAtLimit = 1e-3;  // [V]
  const bool at_limit = u1 <= u_lo_[0] + kAtLimit || u1 >= u_hi_[0] - kAtLimit || u2 <= u_lo_[1] + kAtLimit ||
                        u2 >= u_hi_[1] - kAtLimit;
  const bool two_drives = cfg_.friction_model && v1 != 0.0 && v2 != 0.0;
  // A drive braking while the speed changes (this tick's prediction) works on the other side of its
  // dead band and characteristic than the push that holds the motion, whose error d carries: d
  // learnt from it would carry the other side's error into the push that follows. Not in a hold,
  // where a braking tick is the friction inverse changing sides on the noise.
  const bool braking_transient = Braking(u1, u2, x_(kW)) && std::abs(predicted_change_) > kSteadyChange;
  return at_limit || two_drives || stepped || braking_transient;
}

// A command step whose effect the delay makes uncertain: a delay off by e ticks applies e of the
// last command instead. e is half a tick until the delay is learnt (then its std).
bool SpeedEstimator::CommandStepped(double u1, double u2) const noexcept {
  const double e = cfg_.command_delay_std > 0 ? std::min(0.5, std::sqrt(unstated_delay_var_)) : 0.5;
  return e * std::abs(u1 - last_applied_[0]) > cfg_.input_uncertainty_std ||
         e * std::abs(u2 - last_applied_[1]) > cfg_.input_uncertainty_std;
}

double SpeedEstimator::LateChangeVariance() const noexcept {
  if (!cfg_.late_change_update) return 0.0;
  // With no delay learnt (command_delay_std 0) its variance is 0: counted as learnt.
  const double sd = std::sqrt(unstated_delay_var_);
  if (sd <= kLearntDelayStd) return 0.0;
  const double e = std::max(0.5, sd);
  return unstated_delay_regressor_ * unstated_delay_regressor_ * e * e;
}

double SpeedEstimator::CommandChangeDelayVariance() const noexcept {
  const double delay_error = unstated_delay_regressor_ * std::sqrt(unstated_delay_var_);
  return delay_error * delay_error;
}

// A drive pushes against the rotation (outside the band where the rotation's sign is not known).
bool SpeedEstimator::Braking(double u1, double u2, double w) const noexcept {
  constexpr double kPush = 0.05;                                         // [V]
  if (std::abs(w) < kRotationBand) return false;
  const double against = w > 0 ? -1.0 : 1.0;
  return u1 * against > kPush || u2 * against > kPush;
}

void SpeedEstimator::LearnShaftFraction(double innovation, double innovation_var) noexcept {
  const double h = shaft_fraction_regressor_;
  if (h == 0.0) return;
  // f and the width above the config's are one signed parameter: while the friction is wider (f is
  // then 0) the braking ticks size the width, either way, before f moves again.
  if (friction_.friction_scale() > 1.0 && friction_.shaft_fraction() == 0.0) {
    WidenFriction(innovation, h, innovation_var);
    return;
  }
  innovation_var += CommandChangeDelayVariance();
  const double k = shaft_fraction_var_ * h / (h * h * shaft_fraction_var_ + innovation_var);
  const double f0 = friction_.shaft_fraction(), f1 = f0 + k * innovation;
  friction_.set_shaft_fraction(f1);
  shaft_fraction_var_ = std::max(shaft_fraction_var_ - k * h * shaft_fraction_var_, 0.0);
  // Braking weaker than even a friction all per drive allows: the dead bands are wider than the
  // config's. The part of the correction that f cannot take (below 0) widens the friction's size.
  if (f1 < 0.0) WidenFriction(innovation * f1 / (f1 - f0), h, innovation_var);
}

// A wider dead band per drive brakes as much weaker as f below 0 would, with d keeping the pushes
// along the motion as they were: per unit of k (twice the config's dead zone), the regressor is
// minus f's at k = 1 (f's `h_f` is in the scaled dead zone, k0 of them). d gives up what the wider
// band takes off the last push along the motion, so that no push changes its prediction.
void SpeedEstimator::WidenFriction(double innovation, double h_f, double innovation_var) noexcept {
  const double unit = friction_.shaft_friction();
  // Not while the delay is not learnt: a braking command's effect a tick early or late reads as a
  // weaker braking (the first approach of a run brakes before the delay is known), and at the
  // largest unstated delay the learnt one, the plant's may be larger still; nor with the delay not
  // learnt at all (nothing checks the stated one). Nor right after a reversal, which d lags (its
  // friction error flips with the motion).
  const bool delay_learnt = cfg_.command_delay_std > 0 &&
                            unstated_delay_var_ <= kLearntDelayStd * kLearntDelayStd &&
                            unstated_delay_ < kMaxUnstatedDelayTicks - kLearntDelayStd;
  if (!cfg_.learn_friction_size || !(unit > 0.0) || h_f == 0.0 || !delay_learnt ||
      turn_run_ < kSettledReversalTicks)
    return;
  // From below the config's size (where the pushes along the motion put it: ScaleFriction,
  // LearnFirstPush) only up.
  const double k0 = friction_.friction_scale();
  const double h = -h_f / k0;
  const double gain = friction_width_var_ * h / (h * h * friction_width_var_ + innovation_var);
  // At most as wide as leaves motor 1 a push past its band within its command limit.
  const double k1 = std::clamp(k0 + gain * innovation, std::min(k0, 1.0), std::max(WidestFrictionScale(), 1.0));
  if (k1 == k0) return;
  friction_width_var_ = std::max(friction_width_var_ - gain * h * friction_width_var_, 0.0);
  const double w = x_(kW);
  const double sign = w > 0.0 ? 1.0 : -1.0;
  if (last_push_u1_ * sign > 0.0) {
    const double p0 = PushAt(k0, last_push_u1_, w);
    x_(kD) -= PushAt(k1, last_push_u1_, w) - p0;
  } else {
    friction_.set_friction_scale(k1);
    x_(kD) += (k1 - k0) * unit * sign;
  }
}

// The first pushes of a run. Until the shaft first turns nothing has shown the friction's size, and
// the config's may be 30 % off the rig's: what a motor-1 push along the motion delivers is uncertain
// by that part of the dead zone (friction_size_std of it). d's random walk takes a tenth of a second
// to learn that, while the first approach lands past the reference. A scalar filter on the offset,
// its variance from that spread down to (twice) d's std, moves the friction's size by what it
// learns below the config's (a smaller friction; a larger one stays with d, as everywhere). Only on
// ticks where motor 1 alone pushes along the motion and the speed holds, before the first reversal
// (after it d carries the other way's friction error) and within a settled motion's time of the
// first turn, and not at the largest unstated delay.
void SpeedEstimator::LearnFirstPush(double innovation, double innovation_var) noexcept {
  const double h = first_push_regressor_;
  if (h == 0.0) return;
  if (first_push_var_ <= kFrictionSizeSigmas * kFrictionSizeSigmas * P_(kD, kD)) {
    first_push_var_ = 0.0;  // no more uncertain than d: the filter's work is done
    return;
  }
  // The innovation also carries the noise as measured, and what the delay's uncertainty leaves in
  // the effect of the last command change.
  const double var = std::max(innovation_var, innovation_var_) + CommandChangeDelayVariance();
  const double gain = first_push_var_ * h / (h * h * first_push_var_ + var);
  // The model's size moves by the offset's lower bound (its estimate less one std), where that
  // makes the friction smaller than the config's.
  const double a0 = std::max(first_push_ - std::sqrt(first_push_var_), 0.0);
  first_push_ += gain * innovation;
  first_push_var_ = std::max(first_push_var_ - gain * h * first_push_var_, 0.0);
  const double a1 = std::max(first_push_ - std::sqrt(first_push_var_), 0.0);
  const double unit = friction_.shaft_friction();
  double k1 = friction_.friction_scale() - (a1 - a0) / unit;
  // Back at the config's size exactly: a rounding above it would count as a wider friction
  // (LearnShaftFraction).
  if (std::abs(k1 - 1.0) < 1e-9) k1 = 1.0;
  friction_.set_friction_scale(k1);
}

bool SpeedEstimator::PushesAlong(double u1, double u2, double w) const noexcept {
  return u2 == 0.0 && friction_.DriveEffective(0, u1) * w > 0.0;
}

double SpeedEstimator::PushAt(double k, double u1, double w) noexcept {
  friction_.set_friction_scale(k);
  return EffectiveOf({u1, 0.0}, BlendWeight(w))[0] - friction_.MotionFriction(w);
}

// A d that aids the motion is no brake and no extra friction: it is a friction smaller than the
// config's. It moves from d into the friction's size (FrictionModel::set_friction_scale), which acts
// against either motion and not at rest, and back while d opposes the motion and the size is below
// the config's. Only on ticks where motor 1 pushes along the motion past the (scaled) dead band:
// there the move changes no prediction, since less friction and as much more d push the same.
void SpeedEstimator::ScaleFriction(double u1, double u2) noexcept {
  const double unit = friction_.shaft_friction();
  if (!cfg_.friction_model || !cfg_.learn_friction_size || !(unit > 0.0)) return;
  const double w = x_(kW);
  const double sign = w > 0.0 ? 1.0 : -1.0;
  motion_run_ = sign == motion_sign_ ? motion_run_ + 1 : 1;
  motion_sign_ = sign;
  const bool pushing = PushesAlong(u1, u2, w);
  if (pushing) last_push_u1_ = u1;
  if (!pushing || motion_run_ < kSettledMotionTicks || std::abs(predicted_change_) > kSteadyChange) return;
  // Only what is beyond d's noise (twice its std) moves, either way: the config's friction stays
  // the config's on a plant that has it.
  const double aid = x_(kD) * sign, noise = kFrictionSizeSigmas * disturbance_std();
  const double beyond = aid > noise ? aid - noise : (aid < -noise ? aid + noise : 0.0);
  if (beyond == 0.0) return;
  // What the friction at scale k takes off u1's push (motor 2 is off). On a measured characteristic
  // a change of the dead band moves the push by the map's slope there, not 1: a secant step finds
  // the k that moves `beyond`, and d gives up exactly what the push gains.
  const auto push = [&](double k) { return PushAt(k, u1, w); };
  const double k0 = friction_.friction_scale();
  const double p0 = push(k0);
  // Up only back to the config's size: a d that opposes the motion may as well be a brake.
  const double hi = std::max(k0, 1.0);
  const double trial = std::clamp(k0 - beyond / unit, FrictionModel::kMinFrictionScale, hi);
  const double gained = push(trial) - p0;
  if (trial == k0 || gained * sign <= 0.0) {
    friction_.set_friction_scale(k0);
    return;
  }
  const double k1 = std::clamp(k0 + (trial - k0) * beyond * sign / gained, FrictionModel::kMinFrictionScale, hi);
  x_(kD) -= push(k1) - p0;
}

void SpeedEstimator::LearnUnstatedDelay(double innovation, double innovation_var) noexcept {
  // Only from a command change made in a quiet tick, since a change that answers a surprise (a
  // brake step the model does not know yet) is followed by more of the same surprise, which the
  // regression would read as delay; and only from a change that moves the prediction by more than
  // the noise, since small changes are the loop's answers to its own estimate's errors.
  const double h = unstated_delay_regressor_;
  // A loop the unlearnt delay itself shakes (two ticks late, bang-bang between the limits) has no
  // quiet tick with a change beyond the noise: there the innovations, loud tick after loud tick
  // with no step found, are the delay's error, and they teach it too.
  const bool persistent = loud_share_ > kPersistentLoudShare && !step_settling_;
  if (!(last_quiet_ || persistent) || std::abs(h) < std::sqrt(innovation_var)) return;
  const double k = unstated_delay_var_ * h / (h * h * unstated_delay_var_ + innovation_var);
  unstated_delay_ = std::clamp(unstated_delay_ + k * innovation, -static_cast<double>(delay_),
                               static_cast<double>(kMaxUnstatedDelayTicks));
  unstated_delay_var_ = std::max(unstated_delay_var_ - k * h * unstated_delay_var_, 0.0);
}

const std::array<double, 2>& SpeedEstimator::Written(int ago) const noexcept {
  return written_[static_cast<std::size_t>((written_head_ - ago % kHistory + kHistory) % kHistory)];
}

std::array<double, 2> SpeedEstimator::EffectiveOf(const std::array<double, 2>& u, double s) const noexcept {
  if (!cfg_.friction_model) return u;
  // The same blend as the model: a braking command acts with the rotation's gain.
  std::array<double, 2> v{};
  for (int i = 0; i < 2; ++i)
    v[static_cast<std::size_t>(i)] = s * friction_.Effective(i, u[static_cast<std::size_t>(i)], Region::kPositive) +
                                     (1.0 - s) * friction_.Effective(i, u[static_cast<std::size_t>(i)], Region::kNegative);
  return v;
}

double SpeedEstimator::BandTravel(int i, double from, double to) const noexcept {
  if (!cfg_.friction_model) return 0.0;
  const double k = friction_.friction_scale();
  const double lo = -k * friction_.dead_zone(i, -1.0), hi = k * friction_.dead_zone(i, 1.0);
  return (1.0 - friction_.shaft_fraction()) * (std::clamp(to, lo, hi) - std::clamp(from, lo, hi));
}

// An error in a command change's effect (a gain, a dead band, a delay not quite the model's) starts
// at the change. At the onset a fractional delay spreads a change over two ticks: both count. Later
// in the window a change inside the friction map's dead band counts (one the map predicts no effect
// for, where the plant's band may be narrower or on the shaft) while the innovations before it are
// quiet: those quiet ticks fit a step at an earlier onset as well. A change along the map is the
// loop's answer to what it saw, a step's included.
bool SpeedEstimator::MovedBeforeSurprise(std::size_t onset) const noexcept {
  if (CommandMovedBeyondNoise(command_moves_[onset] + command_moves_[onset - 1])) return true;
  const double loud = kQuietSigmas * std::sqrt(innovation_var_);
  for (std::size_t i = onset; i-- > 0;) {
    if (std::abs(innovations_[i + 1]) >= loud) return false;
    if (CommandMovedBeyondNoise(band_moves_[i])) return true;
  }
  return false;
}

void SpeedEstimator::DetectStep(double innovation, double S, double s) noexcept {
  if (!(cfg_.change_threshold > 0) || cfg_.position.enabled || cfg_.gain != KalmanGainMode::kSteadyState) return;
  constexpr double kNoiseTicks = 200.0;  // the EWMA's memory of the innovation variance [ticks]
  innovation_var_ = std::max(innovation_var_, S);
  for (std::size_t i = kMaxChangeWindow - 1; i > 0; --i) {
    innovations_[i] = innovations_[i - 1];
    quiet_before_[i] = quiet_before_[i - 1];
    command_moves_[i] = command_moves_[i - 1];
    band_moves_[i] = band_moves_[i - 1];
  }
  innovations_[0] = innovation;
  quiet_before_[0] = quiet_run_;
  command_moves_[0] = command_move_ + band_move_;
  band_moves_[0] = band_move_;
  const bool quiet = std::abs(innovation) < kQuietSigmas * std::sqrt(innovation_var_);
  // A settled estimate is ended by two loud innovations in a row, as a transient gives: one alone
  // is the noise's (one tick in 370 at 3 std), and the detector would be blind to a brake for the
  // next kSettledTicks. (The tick that detects a step is loud: a loud remainder right after it ends
  // the quiet run.)
  quiet_run_ = quiet ? quiet_run_ + 1 : (loud_last_ ? 0 : quiet_run_);
  loud_last_ = !quiet;
  innovations_held_ = std::min(innovations_held_ + 1, cfg_.change_window);
  const StepSignature& pos = regions_[0].step;
  const StepSignature& neg = regions_[1].step;
  // The signature of this speed's blend of the regions, once for every hypothesis.
  std::array<double, kMaxChangeWindow> g{};
  for (std::size_t j = 0; j < static_cast<std::size_t>(innovations_held_); ++j)
    g[j] = s * pos.innovation[j] + (1.0 - s) * neg.innovation[j];
  // The step n ticks ago that explains the last n innovations best, and its likelihood ratio.
  double best = 0.0;
  OnsetHypotheses h;
  double S2 = g[0] * g[0];  // sum of g_j^2 over the hypothesis' n ticks
  // From two ticks on: on one tick alone the step's onset is ambiguous by a tick, and its size by
  // a factor of two.
  for (int n = 2; n <= innovations_held_; ++n) {
    const auto nu = static_cast<std::size_t>(n);
    S2 += g[nu - 1] * g[nu - 1];
    // A step onto a settled estimate: after a transient the estimate's own error is no step.
    if (quiet_before_[nu - 1] < kSettledTicks) continue;
    // Nor one whose innovations turn loud only with a command change beyond the noise.
    if (MovedBeforeSurprise(nu - 1)) continue;
    // The innovation of tick j after the onset is innovations_[n - 1 - j] (newest first).
    double S1 = 0.0;
    for (std::size_t j = 0; j < nu; ++j) S1 += g[j] * innovations_[nu - 1 - j];
    h.llr[nu] = S1 * S1 / (S2 * innovation_var_ * innovation_colour_);
    h.size[nu] = S1 / S2;
    h.var[nu] = innovation_var_ * innovation_colour_ / S2;
    h.tested[nu] = true;
    best = std::max(best, h.llr[nu]);
  }
  if (best < cfg_.change_threshold) {
    if (quiet) innovation_var_ += (innovation * innovation - innovation_var_) / kNoiseTicks;
    // Over two quiet innovations in a row, and not in the settling after a detected step: the
    // step's innovation and the remainder the filter then learns are the step's, not the noise's.
    if (since_change_ < kSettledTicks) ++since_change_;
    if (quiet && quiet_before_[0] > 0 && since_change_ >= kSettledTicks) {
      // A correlation rho from one tick to the next makes the variance of a sum of n innovations
      // about (1 + rho) / (1 - rho) times n of theirs.
      innovation_lag_ += (innovation * innovations_[1] - innovation_lag_) / kNoiseTicks;
      const double rho = std::clamp(innovation_lag_ / innovation_var_, 0.0, kMaxLagCorrelation);
      innovation_colour_ = (1.0 + rho) / (1.0 - rho);
    }
    return;
  }
  last_change_ = CorrectByStep(h, best, s);
  // Without change_covariance the corrected estimate is taken as settled: what the step's estimate
  // missed is found as a step again (with it, the exact update learns that, Step's 4.). The tick
  // was a surprise: the command change that answers it teaches no delay.
  last_quiet_ = false;
  innovations_held_ = 0;
  quiet_run_ = kSettledTicks;
  motion_run_ = 0;  // d is not settled: no friction size from it for a while
  ++changes_;
  trend_ = 0.0;
  since_change_ = 0;
}

// The correction is the step's posterior mean over its onsets: each tested onset's size and the
// error it leaves, weighed by exp(LR / 2). The likeliest onset alone comes out too large when a
// sample of noise hides a step's first tick: a later onset then explains the step with fewer
// ticks, at up to twice its size. With change_covariance, what the correction leaves, the
// mixture's covariance over the onsets, joins P, and the exact update follows (Step's 4.).
// Returns the step's size (the same mean).
double SpeedEstimator::CorrectByStep(const OnsetHypotheses& h, double best, double s) noexcept {
  const StepSignature& pos = regions_[0].step;
  const StepSignature& neg = regions_[1].step;
  // The estimate's error (speed, d) per unit step of onset n ticks ago.
  const auto error_of = [&](std::size_t n) {
    return Eigen::Vector2d(s * pos.error[n - 1][0] + (1.0 - s) * neg.error[n - 1][0],
                           s * pos.error[n - 1][1] + (1.0 - s) * neg.error[n - 1][1]);
  };
  std::array<double, kMaxChangeWindow + 1> w{};
  double weights = 0.0, size = 0.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();  // the correction of (speed, d)
  for (std::size_t n = 2; n <= static_cast<std::size_t>(innovations_held_); ++n) {
    if (!h.tested[n] || !(h.llr[n] >= 0.0)) continue;
    w[n] = std::exp(0.5 * (h.llr[n] - best));
    weights += w[n];
    size += w[n] * h.size[n];
    mean += w[n] * h.size[n] * error_of(n);
  }
  if (!(weights > 0.0)) return 0.0;
  mean /= weights;
  x_(kW) += mean(0);
  x_(kD) += mean(1);
  if (cfg_.change_covariance) {
    // Each onset's size variance along its error, and its correction's spread about the mean.
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (std::size_t n = 2; n <= static_cast<std::size_t>(innovations_held_); ++n) {
      if (!(w[n] > 0.0)) continue;
      const Eigen::Vector2d e = error_of(n);
      const Eigen::Vector2d off = h.size[n] * e - mean;
      cov += w[n] * (h.var[n] * e * e.transpose() + off * off.transpose());
    }
    cov /= weights;
    P_(kW, kW) += cov(0, 0);
    P_(kD, kD) += cov(1, 1);
    P_(kW, kD) += cov(0, 1);
    P_(kD, kW) += cov(0, 1);
    step_settling_ = true;
  }
  return size / weights;
}

double SpeedEstimator::BlendWeight(double w) const noexcept {
  if (!(cfg_.region_blend > 0)) return w >= 0 ? 1.0 : 0.0;
  return std::clamp(0.5 + w / (2.0 * cfg_.region_blend), 0.0, 1.0);
}

void SpeedEstimator::Reset(double speed, double disturbance) noexcept {
  x_ << 0.0, speed, disturbance;
  trend_ = 0.0;
  since_command_move_ = 0;
  if (cfg_.gain == KalmanGainMode::kTimeVarying) {
    P_ = P0_;
  } else {
    const double s = BlendWeight(speed);
    P_ = s * regions_[0].P_post + (1.0 - s) * regions_[1].P_post;
  }
  last_t_ = std::numeric_limits<double>::quiet_NaN();
  last_y_ = std::numeric_limits<double>::quiet_NaN();
  last_y_w_ = speed;
  uncertain_now_ = false;
  for (auto& u : written_) u = {0.0, 0.0};
  written_head_ = 0;
  unstated_delay_ = 0.0;
  unstated_delay_var_ = cfg_.command_delay_std * cfg_.command_delay_std;
  unstated_delay_regressor_ = 0.0;
  last_quiet_ = false;
  loud_share_ = 0.0;
  innovations_held_ = quiet_run_ = 0;
  loud_last_ = false;
  innovation_var_ = 0.0;
  innovation_lag_ = 0.0;
  since_change_ = kSettledTicks;
  innovation_colour_ = 1.0;
  changes_ = 0;
  last_change_ = 0.0;
  step_settling_ = false;
  have_position_ = false;
  last_raw_ = {};
  unwrapped_ = {};
  consecutive_bad_ = 0;
  rejected_ = 0;
  reacquired_ = 0;
  reject_run_ = 0;
  reject_sign_ = 0;
  missing_ = 0;
  stale_ = 0;
  position_rejected_ = 0;
  friction_.set_shaft_fraction(shaft_fraction_prior_);
  friction_.set_friction_scale(1.0);
  predicted_change_ = 0.0;
  motion_run_ = 0;
  motion_sign_ = 0.0;
  last_applied_ = {0.0, 0.0};
  last_effective_ = {0.0, 0.0};
  command_move_ = 0.0;
  band_move_ = 0.0;
  rest_run_ = 0;
  shaft_fraction_var_ = cfg_.friction_structure_std * cfg_.friction_structure_std;
  shaft_fraction_regressor_ = 0.0;
  friction_width_var_ = kFrictionWidthStd * kFrictionWidthStd;
  first_push_var_ = std::pow(cfg_.friction_size_std * friction_.shaft_friction(), 2);
  first_push_regressor_ = 0.0;
  first_push_ = 0.0;
  first_turn_sign_ = 0.0;
  turning_ticks_ = 0;
  last_push_u1_ = 0.0;
  turn_run_ = 0;
  turn_sign_ = 0.0;
  ApplyLearntPrior();
}

void SpeedEstimator::ApplyLearntPrior() noexcept {
  if (!learnt_prior_) return;
  const LearntPlant& l = *learnt_prior_;
  if (cfg_.command_delay_std > 0) {
    unstated_delay_ = std::clamp(l.command_delay_ticks - delay_, -static_cast<double>(delay_),
                                 static_cast<double>(kMaxUnstatedDelayTicks));
    unstated_delay_var_ = std::min(l.command_delay_std * l.command_delay_std, cfg_.command_delay_std * cfg_.command_delay_std);
  }
  if (!cfg_.friction_model) return;
  if (cfg_.friction_structure_std > 0) {
    friction_.set_shaft_fraction(l.shaft_fraction);
    shaft_fraction_var_ = std::min(l.shaft_fraction_std * l.shaft_fraction_std,
                                   cfg_.friction_structure_std * cfg_.friction_structure_std);
  }
  // The size as this config bounds it: wider only per drive (the widening's f = 0) and as wide as
  // leaves motor 1 a push. The config's size exactly is none learnt: the first pushes still run.
  if (cfg_.learn_friction_size && l.friction_size != 1.0) {
    const double widest = friction_.shaft_fraction() > 0.0 ? 1.0 : std::max(WidestFrictionScale(), 1.0);
    friction_.set_friction_scale(std::min(l.friction_size, widest));
    first_push_var_ = 0.0;
  }
}

double SpeedEstimator::WidestFrictionScale() const noexcept {
  const double unit = friction_.shaft_friction();
  return unit > 0.0 ? std::min(FrictionModel::kMaxFrictionScale, kWidthHeadroom * u_hi_[0] / unit)
                    : FrictionModel::kMaxFrictionScale;
}

LearntPlant SpeedEstimator::learnt() const noexcept {
  // What this config does not learn goes out as the widest std the file takes: the next run, if it
  // learns it, starts from its own config's std.
  LearntPlant l;
  l.ts = ts_;
  l.command_delay_ticks = command_delay();
  l.command_delay_std = cfg_.command_delay_std > 0 ? unstated_delay_std() : kMaxUnstatedDelayTicks;
  l.shaft_fraction = shaft_fraction();
  const bool structure = cfg_.friction_model && cfg_.friction_structure_std > 0;
  l.shaft_fraction_std = structure ? shaft_fraction_std() : 1.0;
  l.friction_size = cfg_.friction_model && cfg_.learn_friction_size ? friction_scale() : 1.0;
  return l;
}

double SpeedEstimator::speed_std() const noexcept { return std::sqrt(std::max(P_(kW, kW), 0.0)); }
double SpeedEstimator::disturbance_std() const noexcept { return std::sqrt(std::max(P_(kD, kD), 0.0)); }

EstimatorEvent SpeedEstimator::Update(double y, bool valid, double u1_prev, double u2_prev) noexcept {
  EstimatorSample s;
  s.speed = y;
  s.speed_valid = valid;
  return Step(s, u1_prev, u2_prev);
}

EstimatorEvent SpeedEstimator::Update(const EstimatorSample& sample, double u1_prev, double u2_prev) noexcept {
  return Step(sample, u1_prev, u2_prev);
}

EstimatorEvent SpeedEstimator::Step(const EstimatorSample& sample, double u1_written, double u2_written) noexcept {
  // 0. The commands the drives applied over the last tick: the ones written delay_ + e ticks before
  //    (e the learnt unstated delay, fractional: a mix of two consecutive commands).
  written_head_ = (written_head_ + 1) % kHistory;
  written_[static_cast<std::size_t>(written_head_)] = {u1_written, u2_written};
  const double delay = delay_ + unstated_delay_;
  const int newer = static_cast<int>(delay);
  const double frac = delay - newer;
  const std::array<double, 2>& ua = Written(newer);
  const std::array<double, 2>& ub = Written(newer + 1);
  const std::array<double, 2>& u = frac < 0.5 ? ua : ub;  // the one that mostly acts: the regime tests
  const double u1 = u[0], u2 = u[1];
  // 1. Time update with the blended model of the current speed.
  const double s = BlendWeight(x_(kW));
  const std::array<double, 2> va = EffectiveOf(ua, s), vb = EffectiveOf(ub, s);
  const double v1 = (1.0 - frac) * va[0] + frac * vb[0] - (cfg_.friction_model ? friction_.MotionFriction(x_(kW)) : 0.0);
  const double v2 = (1.0 - frac) * va[1] + frac * vb[1];
  // The two regimes share the model (they differ in the gain): this tick's prediction first, the
  // regime from it.
  const Mat3 A = s * regions_[0].A + (1.0 - s) * regions_[1].A;
  const Eigen::Matrix<double, 3, 2> Bu = s * regions_[0].Bu + (1.0 - s) * regions_[1].Bu;
  const Vec3 x_pred = A * x_ + Bu * Eigen::Vector2d(v1, v2);
  predicted_change_ = x_pred(kW) - x_(kW);
  const bool stepped = CommandStepped(u1, u2);
  uncertain_now_ = InputUncertain(u1, u2, v1, v2, stepped);
  band_move_ = std::abs(Bu(kW, 0) * BandTravel(0, last_applied_[0], u1)) +
               std::abs(Bu(kW, 1) * BandTravel(1, last_applied_[1], u2));
  last_applied_ = {u1, u2};
  const auto& gains = uncertain_now_ ? uncertain_ : regions_;
  const RegionData& pos = gains[0];
  const RegionData& neg = gains[1];
  command_move_ = std::abs(Bu(kW, 0) * (v1 - last_effective_[0]) + Bu(kW, 1) * (v2 - last_effective_[1]));
  last_effective_ = {v1, v2};
  // The step detector looks at a turning shaft only: at rest stiction holds it whatever d is.
  constexpr double kTurning = 0.2;  // [V]
  const bool turning = std::abs(x_(kW)) >= kTurning;
  // The input certain, the shaft turning and holding its speed: where d learns what the model misses.
  const bool holding = !uncertain_now_ && turning && std::abs(predicted_change_) <= kSteadyChange;
  // d's trend: learnt and applied while holding, kSettledTicks after a command move beyond the noise
  // and after a step of d (in the steady-state update, 4.); it fades on every other tick and is the
  // turning shaft's (d flips with the motion).
  since_command_move_ = CommandMovedBeyondNoise(command_move_) ? 0 : std::min(since_command_move_ + 1, kSettledTicks);
  const bool trend_learns = cfg_.disturbance_trend_gain > 0.0 && holding && since_command_move_ >= kSettledTicks &&
                            since_change_ >= kSettledTicks;
  const double trend = trend_;
  trend_ = turning ? kTrendFade * trend_ : 0.0;
  const double turn_sign = turning ? (x_(kW) > 0.0 ? 1.0 : -1.0) : 0.0;
  turn_run_ = turning && turn_sign == turn_sign_ ? std::min(turn_run_ + 1, kSettledReversalTicks) : 0;
  turn_sign_ = turn_sign;
  if (turning && first_turn_sign_ == 0.0) first_turn_sign_ = turn_sign;
  if (turning && turning_ticks_ <= kSettledMotionTicks) ++turning_ticks_;
  // The first pushes are over at the first reversal, or a settled motion's time after the first turn.
  if ((turning && turn_sign != first_turn_sign_) || turning_ticks_ > kSettledMotionTicks) first_push_var_ = 0.0;
  const Mat3 P_pred = A * P_ * A.transpose() + (uncertain_now_ ? W_uncertain_ : W_);
  unstated_delay_regressor_ = 0.0;
  if (cfg_.command_delay_std > 0) {
    const double p = cfg_.command_delay_process_std;
    unstated_delay_var_ = std::min(unstated_delay_var_ + p * p, cfg_.command_delay_std * cfg_.command_delay_std);
    unstated_delay_regressor_ = Bu(kW, 0) * (vb[0] - va[0]) + Bu(kW, 1) * (vb[1] - va[1]);
  }
  shaft_fraction_regressor_ = 0.0;
  if (cfg_.friction_model && cfg_.friction_structure_std > 0) {
    const double p = cfg_.friction_structure_process_std;
    shaft_fraction_var_ = std::min(shaft_fraction_var_ + p * p, cfg_.friction_structure_std * cfg_.friction_structure_std);
    friction_width_var_ = std::min(friction_width_var_ + p * p, kFrictionWidthStd * kFrictionWidthStd);
    // A tick right after a command step counts with what the delay's uncertainty leaves in the
    // step's effect (in the innovation's variance, LearnShaftFraction): a run's first landing brakes
    // with a new command every tick, and shows the structure first. Only where the delay is learnt
    // (with it fixed nothing bounds that error), and on a shaft that has turned one way for a while
    // and that the tachometer sees turning: a push from rest whose estimate drifted past zero is
    // no braking.
    const bool measured_turning = std::isfinite(last_y_) && last_y_ * x_(kW) > 0.0 &&
                                  std::abs(last_y_) >= kRotationBand;
    const bool step_counts = cfg_.command_delay_std > 0 && turn_run_ >= kTurnedTicks && measured_turning;
    if (Braking(u1, u2, x_(kW)) && (!stepped || step_counts)) {
      const auto per_f = [&](int i, double c) {
        return s * friction_.EffectivePerShaftFraction(i, c, Region::kPositive) +
               (1.0 - s) * friction_.EffectivePerShaftFraction(i, c, Region::kNegative);
      };
      shaft_fraction_regressor_ = Bu(kW, 0) * (per_f(0, u1) - friction_.MotionFrictionPerShaftFraction(x_(kW))) +
                                  Bu(kW, 1) * per_f(1, u2);
    }
  }
  first_push_regressor_ = 0.0;
  if (cfg_.friction_model && cfg_.learn_friction_size && first_push_var_ > 0.0) {
    // Motor 1 alone pushing along the motion, holding the speed; not at the largest unstated
    // delay the learnt one: the plant's may be larger still.
    const bool delay_in_range = unstated_delay_ < kMaxUnstatedDelayTicks - kLearntDelayStd;
    if (holding && PushesAlong(u1, u2, x_(kW)) && delay_in_range)
      first_push_regressor_ = A(kW, kD) * (x_(kW) > 0.0 ? 1.0 : -1.0);
  }
  x_ = x_pred;
  P_ = P_pred;

  // 2. Which measurements are usable: stale samples are dropped whole.
  const bool stale = std::isfinite(sample.t) && std::isfinite(last_t_) && sample.t <= last_t_;
  if (stale) ++stale_;
  else if (std::isfinite(sample.t)) last_t_ = sample.t;
  Vec3 z = Vec3::Zero();
  std::array<bool, 3> have{!stale && sample.speed_valid && std::isfinite(sample.speed), false, false};
  z(0) = sample.speed;
  if (cfg_.position.enabled && !stale && sample.position_valid) {
    const std::array<std::int16_t, 2> raw{sample.pos1, sample.pos2};
    if (!have_position_) {
      // The reference: theta counts from here. No position correction on this tick.
      have_position_ = true;
      last_raw_ = raw;
      unwrapped_ = {};
      x_(kTheta) = 0.0;
      P_.row(kTheta).setZero();
      P_.col(kTheta).setZero();
      P_(kTheta, kTheta) = 0.5 * r2_(1);
    } else {
      for (std::size_t i = 0; i < 2; ++i) {
        // The wrapped difference of two int16 readings is the motion since the last one.
        const auto delta = static_cast<std::int16_t>(static_cast<std::uint16_t>(raw[i]) -
                                                     static_cast<std::uint16_t>(last_raw_[i]));
        unwrapped_[i] += delta;
        last_raw_[i] = raw[i];
        z(static_cast<Eigen::Index>(i) + 1) =
            cfg_.position.signs[i] * unwrapped_[i] / cfg_.position.counts_per_volt_second;
        have[i + 1] = true;
      }
    }
  }

  // 3. Innovation gate of each channel against the predicted covariance.
  const Eigen::Index rows[3] = {kW, kTheta, kTheta};  // the state each channel measures
  std::array<bool, 3> use{false, false, false};
  bool all = true;
  const int channels = cfg_.position.enabled ? 3 : 1;
  for (int j = 0; j < channels; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    if (!have[ju]) {
      all = false;
      continue;
    }
    const double nu = z(j) - x_pred(rows[j]);
    const double S = P_pred(rows[j], rows[j]) + r2_(j);
    use[ju] = std::abs(nu) <= cfg_.outlier_sigmas * std::sqrt(S);
    if (j == 0 && !use[0] && std::isfinite(last_y_)) {
      // Far from the prediction: a spike only if it also jumps from the last accepted sample by more
      // than the predicted change since then (the jump carries that sample's noise as well).
      const double jump = (z(0) - last_y_) - (x_pred(kW) - last_y_w_);
      use[0] = std::abs(jump) <= cfg_.outlier_sigmas * std::sqrt(S + r2_(0));
    }
    if (!use[ju]) {
      all = false;
      if (j > 0) ++position_rejected_;
    }
  }
  // Rest: two used samples in a row inside the motion-sign band (d held there, 4.).
  rest_run_ = have[0] && use[0] && std::abs(z(0)) < FrictionModel::kMotionSignBand ? rest_run_ + 1 : 0;
  EstimatorEvent event = EstimatorEvent::kUpdated;
  if (!have[0]) {
    if (!stale) ++missing_;
    ++consecutive_bad_;
    event = EstimatorEvent::kPredictedOnly;
  } else if (!use[0]) {
    const double nu = z(0) - x_pred(kW);
    const int sign = nu > 0 ? 1 : -1;
    reject_run_ = sign == reject_sign_ ? reject_run_ + 1 : 1;
    reject_sign_ = sign;
    if (cfg_.reacquire_after > 0 && reject_run_ >= cfg_.reacquire_after) {
      // Not a spike: the shaft really is there. Take the measurement and go on.
      x_(kW) = z(0);
      last_y_ = last_y_w_ = z(0);
      reject_run_ = 0;
      consecutive_bad_ = 0;
      ++reacquired_;
      last_quiet_ = false;
      return EstimatorEvent::kReacquired;
    }
    ++rejected_;
    ++consecutive_bad_;
    event = EstimatorEvent::kRejected;
  } else {
    consecutive_bad_ = 0;
    reject_run_ = 0;
    LearnShaftFraction(z(0) - x_pred(kW), P_pred(kW, kW) + r2_(0));
    // Not while a detected step settles: d's variance is the step's then, and the command changes
    // answer the step.
    if (!step_settling_) LearnFirstPush(z(0) - x_pred(kW), P_pred(kW, kW) + r2_(0));
    // A shaft that stiction holds does not answer a command change: no delay to learn from it.
    if (rest_run_ < 2) LearnUnstatedDelay(z(0) - x_pred(kW), P_pred(kW, kW) + r2_(0));
  }
  const bool within = std::abs(z(0) - x_pred(kW)) <= kQuietSigmas * std::sqrt(P_pred(kW, kW) + r2_(0));
  last_quiet_ = !step_settling_ && have[0] && use[0] && within;
  if (have[0]) loud_share_ += kLoudShareGain * ((within ? 0.0 : 1.0) - loud_share_);

  // 4. Measurement update: the steady-state gain when every channel passed, else the exact
  //    sequential update of the channels that did (also the time-varying filter and a late change).
  const double late_var = LateChangeVariance();
  const bool late_change = rest_run_ < 2 && late_var > kLateChangeShare * W_uncertain_(kW, kW);
  // A detected step's covariance settles under the exact update (CorrectByStep), not at rest, where
  // the steady-state branch holds d.
  if (rest_run_ >= 2) step_settling_ = false;
  if (all && cfg_.gain == KalmanGainMode::kSteadyState && !late_change && !step_settling_) {
    Vec3 nu = Vec3::Zero();
    for (int j = 0; j < channels; ++j) nu(j) = z(j) - x_pred(rows[j]);
    Vec3 dx = (s * pos.L + (1.0 - s) * neg.L) * nu;
    P_ = s * pos.P_post + (1.0 - s) * neg.P_post;
    if (uncertain_now_) {
      // The uncertain input slows d only where it grows: a d that returns towards zero (a brake
      // released while the drives are still saturated) takes the certain gain's step, up to zero.
      // The speed keeps the uncertain gain: the input's effect on it is what is uncertain.
      const double certain = (s * regions_[0].L.row(kD) + (1.0 - s) * regions_[1].L.row(kD)) * nu;
      if (certain * x_pred(kD) < 0.0) dx(kD) = std::abs(certain) > std::abs(x_pred(kD)) ? -x_pred(kD) : certain;
    }
    // At rest stiction holds the shaft against any torque below breakaway: d is not observable
    // there and keeps its value (it would wind up against a push that does not move the shaft).
    // Rest is two samples in a row inside the motion-sign band (whatever the model predicts: it
    // knows no stiction): a reversal at more than 20 V/s (a 4 Hz sine of 1 V: 25 V/s) passes the
    // band within one tick, and d follows it through. (Steady-state gain only: the time-varying
    // filter and the ticks with a channel rejected update d as usual.)
    if (rest_run_ >= 2) dx(kD) = 0.0;
    x_ += dx;  // x_pred, and what a widening of the friction moved d by (LearnShaftFraction)
    if (trend_learns && rest_run_ < 2) {
      x_(kD) += trend;
      const double max_trend = kMaxTrendRate * ts_;
      trend_ = std::clamp(trend + cfg_.disturbance_trend_gain * dx(kD), -max_trend, max_trend);
    }
    if (!uncertain_now_ && turning) ScaleFriction(u1, u2);
    else motion_run_ = 0;
    if (uncertain_now_ || !turning) innovations_held_ = quiet_run_ = 0;
    else DetectStep(nu(0), P_pred(kW, kW) + r2_(0), s);
    last_y_ = z(0);
    last_y_w_ = x_(kW);
    return event;
  }
  // The step detector starts again after a gap, a late change and a settling step alike: from
  // kSettledTicks quiet ticks on (armed at once after a settled step, it took the loop's answer to a
  // brake for another step where the plant has more delay than the estimator learns).
  innovations_held_ = quiet_run_ = motion_run_ = 0;
  if (late_change) P_(kW, kW) += late_var;
  for (int j = 0; j < channels; ++j) {
    if (!use[static_cast<std::size_t>(j)]) continue;
    const Vec3 PC = P_.col(rows[j]);
    const double S = PC(rows[j]) + r2_(j);
    const Vec3 K = PC / S;
    x_ += K * (z(j) - x_(rows[j]));
    P_ -= K * PC.transpose();
  }
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  // Settled once d's posterior variance is back within kStepSettledShare of the steady state's of
  // the gain this tick's input takes: an uncertain tick's steady-state branch lets a d that returns
  // towards zero (a brake released with the drives at their limits) take the certain gain's step,
  // which the exact update with the uncertain input's process noise would not.
  if (step_settling_ &&
      P_(kD, kD) <= kStepSettledShare * (s * pos.P_post(kD, kD) + (1.0 - s) * neg.P_post(kD, kD)))
    step_settling_ = false;
  if (use[0]) {
    last_y_ = z(0);
    last_y_w_ = x_(kW);
  }
  return event;
}

EstimatorConfig ParseEstimatorConfig(const YamlNode& n) {
  n.CheckKeys({"measurement_std", "speed_process_std", "disturbance_process_std", "disturbance_trend_gain", "outlier_sigmas",
               "fault_after_rejections", "reacquire_after", "friction_smoothing", "gain", "initial_speed_std",
               "initial_disturbance_std", "region_blend", "input_uncertainty_std", "friction_structure_std",
               "friction_structure_process_std", "learn_friction_size", "friction_size_std", "late_change_update",
               "change_threshold", "change_window", "change_covariance",
               "command_delay_std", "command_delay_process_std", "position"});
  EstimatorConfig c;
  if (n.Has("measurement_std")) c.measurement_std = ReadPositive(n, "measurement_std");
  if (n.Has("speed_process_std")) c.speed_process_std = ReadNonNegative(n, "speed_process_std");
  if (n.Has("disturbance_process_std")) c.disturbance_process_std = ReadPositive(n, "disturbance_process_std");
  c.disturbance_trend_gain = ReadInRange(n, "disturbance_trend_gain", 0.0, 0.2, c.disturbance_trend_gain);
  c.outlier_sigmas = ReadInRange(n, "outlier_sigmas", 1.0, 1000.0, c.outlier_sigmas);
  if (const auto f = n.Optional("fault_after_rejections")) {
    const long v = f->AsInt();
    if (v < 1 || v > 100000) f->Fail("must be an integer in [1, 100000], got " + std::to_string(v));
    c.fault_after_rejections = static_cast<int>(v);
  }
  if (const auto f = n.Optional("reacquire_after")) {
    const long v = f->AsInt();
    if (v < 0 || v > 1000) f->Fail("must be an integer in [0, 1000], got " + std::to_string(v));
    c.reacquire_after = static_cast<int>(v);
  }
  if (n.Has("friction_smoothing")) c.friction_smoothing = ReadPositive(n, "friction_smoothing");
  if (const auto g = n.Optional("gain")) {
    const std::string v = g->AsString();
    if (v == "steady_state") c.gain = KalmanGainMode::kSteadyState;
    else if (v == "time_varying") c.gain = KalmanGainMode::kTimeVarying;
    else g->Fail("expected steady_state or time_varying, got '" + v + "'");
  }
  if (n.Has("initial_speed_std")) c.initial_speed_std = ReadPositive(n, "initial_speed_std");
  if (n.Has("initial_disturbance_std")) c.initial_disturbance_std = ReadPositive(n, "initial_disturbance_std");
  c.region_blend = ReadInRange(n, "region_blend", 0.0, 1.0, c.region_blend);
  c.input_uncertainty_std = ReadInRange(n, "input_uncertainty_std", 0.0, 5.0, c.input_uncertainty_std);
  c.friction_structure_std = ReadInRange(n, "friction_structure_std", 0.0, 1.0, c.friction_structure_std);
  c.friction_structure_process_std =
      ReadInRange(n, "friction_structure_process_std", 0.0, 0.1, c.friction_structure_process_std);
  if (const auto f = n.Optional("learn_friction_size")) c.learn_friction_size = f->AsBool();
  c.friction_size_std = ReadInRange(n, "friction_size_std", 0.0, 1.0, c.friction_size_std);
  if (const auto f = n.Optional("late_change_update")) c.late_change_update = f->AsBool();
  if (const auto f = n.Optional("change_covariance")) c.change_covariance = f->AsBool();
  c.change_threshold = ReadInRange(n, "change_threshold", 0.0, 1000.0, c.change_threshold);
  if (const auto f = n.Optional("change_window")) {
    const long v = f->AsInt();
    if (v < 1 || v > kMaxChangeWindow)
      f->Fail("must be an integer in [1, " + std::to_string(kMaxChangeWindow) + "], got " + std::to_string(v));
    c.change_window = static_cast<int>(v);
  }
  c.command_delay_std = ReadInRange(n, "command_delay_std", 0.0, kMaxUnstatedDelayTicks, c.command_delay_std);
  c.command_delay_process_std = ReadInRange(n, "command_delay_process_std", 0.0, 0.1, c.command_delay_process_std);
  if (const auto p = n.Optional("position")) {
    p->CheckKeys({"enabled", "counts_per_volt_second", "signs", "noise_counts"});
    if (const auto e = p->Optional("enabled")) c.position.enabled = e->AsBool();
    if (p->Has("counts_per_volt_second"))
      c.position.counts_per_volt_second = ReadPositive(*p, "counts_per_volt_second");
    if (const auto s = p->Optional("signs")) {
      const std::vector<YamlNode> items = s->Items();
      if (items.size() != 2) s->Fail("expected 2 signs (pos1, pos2), got " + std::to_string(items.size()));
      for (std::size_t i = 0; i < 2; ++i) {
        const double v = items[i].AsDouble();
        if (v != 1.0 && v != -1.0) items[i].Fail("must be 1 or -1, got " + items[i].AsString());
        c.position.signs[i] = v;
      }
    }
    if (p->Has("noise_counts")) c.position.noise_counts = ReadPositive(*p, "noise_counts");
  }
  return c;
}

}  // namespace rigmpc
