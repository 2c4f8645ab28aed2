#pragma once
// Kalman filter of the shaft speed w and an input disturbance d (the estimator/ library;
// docs/estimator.md has the derivation, the tuning note and the measured numbers).
//
// Model, per region of the gain schedule (sign of the speed), exact ZOH of
//   w' = a w + B1 (v1 + d) + B2 v2,   d' = 0 (+ a random walk per tick),
//   y = w + v                                   (tachometer [V])
// and, with position fusion, theta' = w (theta in V*s, the integral of the speed) and
//   p_i = sign_i * unwrapped_counts_i / counts_per_volt_second = theta + v_i   (i = 1, 2).
//
// Units of d: motor-1 command volts of the current region's model, i.e. the command motor 1 would
// need to add to cancel it. A brake command of b V opposes the motion with the effort of b V on
// motor 1 (docs/design.md); in d that is d ~ -b sign(w) (gain_1 / tau) / B1, about 1.06 b with the
// shipped emulator (its shaft pole and gain differ a little from eq. 3.9's). v_i is the effective
// part of the command u_i (FrictionModel::Effective: the dead zone, or the identified static
// characteristic, inverted; blended over the regions as the model) when the friction model is
// enabled, else u_i itself; then d also carries the dead zones (about -1 V * sign(u)), the gain error
// and every other offset of the linear model: a static inverse u1 = u1_model(r) - d is offset-free.
//
// Uncertain input: while a drive is at its command limit, both drives push (with the friction
// model) or a drive brakes (pushes against the rotation) while the speed changes, and on the tick
// after a command step whose effect the delay makes uncertain by more than input_uncertainty_std (a
// delay off by e ticks applies e of the old command; e is half a tick until the delay is learnt,
// then its std), the effective command that reaches the shaft is known only roughly: at full
// command the drives run into their back-EMF headroom, two drives may lose two dead zones or one
// friction on the shaft, and a braking drive works on the other side of its dead band and
// characteristic than the push whose error d carries. Then the filter uses a second gain, designed
// with the speed's process noise raised by B1 * input_uncertainty_std per tick: it follows the
// tachometer closely and d learns little, so that d does not wind up on a model error that holds
// only in that regime (the disturbance state is the controller's integrator; this is its
// anti-windup). A correction that takes d back towards zero moves d by the certain gain's step (up
// to zero): a brake released while the drives are saturated is unlearned at once instead of at the
// slow rate. The step detector and the friction size's learning pause on those ticks.
//
// A command change applied a fraction of a tick early or late (the unstated delay off by e) moves
// the speed by e times the change's effect: on a tick where that is at least half the uncertain
// input's std, the filter takes (late_change_update, on by default) the exact update with it in
// the speed's variance, e at least half a tick until the delay is learnt (its estimate then comes
// from the very transient and can be off by more than its std), none after. The speed then
// follows the tachometer, and d does not learn the error of a command step taken a tick late (on
// a plant one tick later than stated, 2.5 V of braking: 0.4 V of d).
//
// At rest (two samples in a row inside FrictionModel::kMotionSignBand) stiction holds the shaft
// against any torque below breakaway; the model knows no stiction, d is not observable and keeps
// its value (steady-state gain), and no command delay is learnt.
//
// Friction structure: with the friction model the filter also learns the shaft fraction f of the
// friction (model/friction.hpp: 0 a dead band per drive, 1 one Coulomb friction on the shaft),
// a scalar Kalman filter on the tachometer's innovation with the regressor B (dv/df) over the ticks
// where a drive brakes against the rotation (on the tick after a command step with what the
// delay's uncertainty leaves in the step's effect added to the innovation variance): there the
// two structures differ by twice the dead zone, and nowhere else by as much. It starts from plant.friction with friction_structure_std and
// walks by friction_structure_process_std per tick; the controller reads it (shaft_fraction()).
//
// Friction size: a d that aids the motion is no brake and no extra friction but a friction smaller
// than the config's; taken as a push it puts the dead band inverse's jump where the plant has none.
// The part of it beyond d's noise moves into the friction's scale k (model/friction.hpp: every
// dead band and the shaft friction k times the config's), and back while d opposes the motion and
// k < 1, on ticks where motor 1 pushes along a settled, steady motion past the scaled band: there
// less friction and as much more d predict the same. A wider friction opposes the pushes as a brake
// does, and is told apart only on the braking ticks, where a wider dead band per drive brakes
// weaker and a brake stronger: the part of the structure's correction there that would take f
// below 0 widens k above 1 (its own scalar filter, with d giving back what the wider band takes off
// the last push), once the command delay is learnt, from wherever k is. The first pushes of a run
// along the motion learn a smaller k from the innovation itself (friction_size_std; d's random walk
// is slower than the first approach): by the part of their offset beyond one std of it, until that
// std is down to twice d's or the shaft first reverses. The controller reads it (friction_scale()).
//
// Outliers: a sample is rejected only when it is far from the prediction (outlier_sigmas innovation
// std) and also jumps from the last accepted sample by more than the predicted change allows: a
// spike jumps, a shaft that the model mispredicts drifts. A drift far from the prediction is used.
//
// Command delay: with plant.command_delay_ticks = D the command passed to Update() is the one
// written last tick, and the drives apply the one written D ticks before it; the filter keeps the
// commands in flight and predicts with the applied one. On top of D it learns the delay's error,
// the part the config does not state, e in [-D, kMaxUnstatedDelayTicks] ticks (an overstated delay
// is learnt back down), fractional: the shaft sees (1 - frac) of the command written floor(D + e)
// ticks before and frac of the one before that.
// A scalar Kalman filter on the tachometer's innovation with the regressor B (dv/de), which is not
// zero only where the command changed: a tick late, a command step shows in the speed one tick
// later; what else the model misses (a gain, a friction) is in step with the change itself, and is
// kept out by learning only from changes made in quiet ticks that move the prediction beyond the
// noise. It starts at 0 with command_delay_std and walks by command_delay_process_std;
// the controller reads it (command_delay()) and predicts through it.
//
// Ramped disturbances: d's model is a random walk, and a disturbance that ramps (a brake ramped at
// 1 V/s) is followed a few ticks late, and the held speed with it. A fixed-gain integrator beside
// the filter (P, the gains and the step detector's signatures stay the random walk's) learns d's
// trend, its change per tick: disturbance_trend_gain of each of d's corrections, on the ticks of
// the steady-state update with every channel used where the shaft holds its speed (the input
// certain, turning, the predicted change within kSteadyChange) kSettledTicks after the last command
// change beyond the noise and the last detected step of d; there d moves on by the trend as well. Its
// time constant is ts / disturbance_trend_gain (0.5 s at 0.01): a ramp much longer than that loses
// its lag, a 1 s ramp a fifth to a third of it, and d runs on past a ramp's end for about as long.
// Elsewhere the trend fades by kTrendFade per tick, it is cleared where the shaft does not turn (d
// flips with the motion) and by a detected step, and |trend| <= kMaxTrendRate * ts.
//
// Region switching: the two regions' models and steady-state gains are blended linearly over
// |w^| < region_blend, so the filter is a continuous function of its state and the estimate never
// jumps when the speed changes sign (region_blend = 0 switches hard; the state is carried over).
//
// Real-time: Reset() and Update() never allocate, lock or throw (tests/estimator proves it).

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "rigmpc/estimator/learnt_plant.hpp"
#include "rigmpc/model/friction.hpp"
#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

/// Steady-state gain (from the DARE, the default) or the Riccati recursion run each tick from the
/// initial covariance (faster convergence at start-up; it tends to the same gain).
enum class KalmanGainMode : std::uint8_t { kSteadyState, kTimeVarying };

/// Optional fusion of the two position sensors (raw int16 counts, wrapping).
struct PositionFusionConfig {
  bool enabled{false};
  double counts_per_volt_second{200.0};    // raw counts per (speed V * s)
  std::array<double, 2> signs{1.0, -1.0};  // pos2 is mounted reversed
  double noise_counts{0.577};              // per sensor: sqrt(0.5^2 + 1/12) (noise + 1-count rounding)
};

/// The longest window of the step detector [ticks].
inline constexpr int kMaxChangeWindow = 16;

/// Defaults derived from config/emulator.yaml's sensors (docs/estimator.md, "Tuning").
struct EstimatorConfig {
  double measurement_std{0.0100};          // tachometer: sqrt(0.01^2 + 0.001^2/12) [V]
  double speed_process_std{0.0005};        // model error per tick [V]
  double disturbance_process_std{0.005};   // random-walk step of d per tick [motor-1 command V]
  // The share of each of d's corrections that its trend (change per tick) learns where the shaft
  // holds its speed ("Ramped disturbances" above): a ramped disturbance is followed with less lag. 0: off.
  double disturbance_trend_gain{0.01};
  /// Innovations beyond this many std are rejected. Large on purpose: a brake step of b V makes
  /// innovations up to ~17 b std (they are not Gaussian noise); 30 passes steps up to ~1.7 V and
  /// rejects a 2 V spike (175 std).
  double outlier_sigmas{30.0};
  int fault_after_rejections{20};          // consecutive rejected or missing samples: sensor fault
  // This many consecutive tachometer innovations beyond the gate with the same sign are a real
  // change (a fast transient the linear model misses), not a spike: the speed state takes the
  // measurement and the filter goes on. 0 disables it.
  int reacquire_after{3};
  bool friction_model{false};              // commands -> effective commands (set by the controller)
  double friction_smoothing{0.05};         // FrictionModel's smoothing (not used by the estimator) [V]
  KalmanGainMode gain{KalmanGainMode::kSteadyState};
  double initial_speed_std{0.0100};        // time-varying start: std of the speed at Reset [V]
  double initial_disturbance_std{1.0};     // time-varying start: std of d at Reset [command V]
  double region_blend{0.05};               // |speed| band where the regions are blended [V]
  double input_uncertainty_std{0.5};       // the effective command's uncertainty in the uncertain regime [V]
  double friction_structure_std{0.5};      // std of the shaft fraction at Reset; 0: fixed at plant.friction
  double friction_structure_process_std{0.002};  // its random-walk step per tick
  // The friction's size: a d that aids the motion is read as less friction, a braking weaker than
  // the dead bands allow as a wider one (with the structure and the delay learnt).
  bool learn_friction_size{true};
  // ... and the first pushes of a run, before d has learnt anything, learn a smaller one at once:
  // the std of the friction's size at Reset (of the config's) that they start from; 0: not.
  double friction_size_std{0.2};
  // Until the command delay is learnt, a command change's effect half a tick early or late goes
  // into the speed's variance (the exact update on such a tick), not into d; false: not.
  bool late_change_update{true};
  // Step detection (a step of d, e.g. a brake): the generalized likelihood ratio of a step of d in
  // the last change_window ticks' tachometer innovations, in units of the innovation variance
  // (measured online in the quiet ticks, at least the design's), times what their correlation
  // from one tick to the next makes of a sum of them (a model error that the loop's own commands
  // meet, e.g. a stronger drive on a sine, is no white noise). Past change_threshold the state
  // takes the estimated step at once. Onsets only onto a settled estimate and where the applied
  // command was steady (a command change meets every gain or friction error of the model at its
  // onset). 0: off (also with position fusion or the time-varying gain).
  double change_threshold{20.0};           // [chi-square, 1 degree of freedom]
  int change_window{10};                   // [ticks], at most kMaxChangeWindow
  // A detected step's size is uncertain, the more so the fewer ticks it was found from (and a brake
  // that builds up over its first ticks is found short). true: the size's posterior covariance
  // over the onsets joins the state's, and the exact update follows until d's variance is back
  // near the steady state's, so the filter learns what the correction missed at a high gain for a
  // few ticks; false: the steady-state gain at once (the remainder at d's random-walk pace).
  bool change_covariance{true};
  double command_delay_std{0.5};           // std of the unstated command delay at Reset [ticks]; 0: none learnt
  double command_delay_process_std{0.002}; // its random-walk step per tick [ticks]
  PositionFusionConfig position{};
};

enum class EstimatorEvent : std::uint8_t {
  kUpdated,        // the tachometer sample corrected the prediction
  kPredictedOnly,  // no usable tachometer sample (missing, NaN, stale): prediction only
  kRejected,       // the tachometer innovation failed the gate
  kReacquired,     // consistent out-of-gate samples: the speed state was reset to the measurement
};

/// One tick's measurements. The plain Update(y, valid, ...) overload fills speed only.
struct EstimatorSample {
  double speed{std::numeric_limits<double>::quiet_NaN()};  // tachometer [V]
  bool speed_valid{false};
  /// Sample time [s]; a sample not newer than the last used one is stale. NaN: not checked.
  double t{std::numeric_limits<double>::quiet_NaN()};
  bool position_valid{false};
  std::int16_t pos1{};  // raw counts
  std::int16_t pos2{};
};

/// The discrete filter design of one region (setup time; may allocate and throw).
/// States: [w, d], or [theta, w, d] with position fusion. Measurements: [y], or [y, p1, p2].
struct KalmanDesign {
  Eigen::MatrixXd A;      // x+ = A x + Bu u
  Eigen::MatrixXd Bu;
  Eigen::MatrixXd C;
  Eigen::MatrixXd W;      // process noise covariance per tick
  Eigen::MatrixXd V;      // measurement noise covariance
  Eigen::MatrixXd P;      // steady-state predicted covariance (the dual DARE's solution)
  Eigen::MatrixXd L;      // x^ = x- + L (z - C x-)
  Eigen::VectorXd innovation_std;  // sqrt(diag(C P C' + V))
};

/// Builds the augmented model of `region` and solves its DARE (model/riccati.hpp).
/// Throws std::invalid_argument for a bad config.
KalmanDesign DesignKalman(const PlantConfig& plant, const EstimatorConfig& config, Region region);

class SpeedEstimator {
 public:
  /// Precomputes both regions' models and steady-state gains; throws std::invalid_argument on a
  /// bad config.
  SpeedEstimator(const PlantConfig& plant, const EstimatorConfig& config);

  /// Restarts from a known speed (and disturbance); clears the counters, the position reference
  /// and, for the time-varying gain, sets the initial covariance.
  void Reset(double speed, double disturbance = 0.0) noexcept;
  /// One tick: predict with the commands applied since the last tick, then correct with y if valid.
  EstimatorEvent Update(double y, bool valid, double u1_prev, double u2_prev) noexcept;
  /// The same with every sensor (positions are used when fusion is enabled).
  EstimatorEvent Update(const EstimatorSample& sample, double u1_prev, double u2_prev) noexcept;

  double speed() const noexcept { return x_(kW); }
  double disturbance() const noexcept { return x_(kD); }
  /// The integrated speed since the first position sample after Reset [V s] (fusion only).
  double angle() const noexcept { return x_(kTheta); }
  /// Posterior standard deviations of the speed and disturbance estimates.
  double speed_std() const noexcept;
  double disturbance_std() const noexcept;
  Region region() const noexcept { return RegionOf(x_(kW)); }
  bool sensor_fault() const noexcept { return consecutive_bad_ >= cfg_.fault_after_rejections; }
  /// Consecutive rejected or missing samples so far.
  int consecutive_rejections() const noexcept { return consecutive_bad_; }
  long rejected() const noexcept { return rejected_; }
  long reacquired() const noexcept { return reacquired_; }
  long missing() const noexcept { return missing_; }
  long stale() const noexcept { return stale_; }
  long position_rejected() const noexcept { return position_rejected_; }
  bool fusing_position() const noexcept { return cfg_.position.enabled; }
  /// The steady-state tachometer gain [L_w, L_d] of a region (fusion: the tachometer column), and
  /// the one used while the input is uncertain.
  const Eigen::Vector2d& gain(Region r) const noexcept { return regions_[Index(r)].tach_gain; }
  const Eigen::Vector2d& uncertain_gain(Region r) const noexcept { return uncertain_[Index(r)].tach_gain; }
  /// The learnt fraction of the friction on the shaft (0 per drive, 1 on the shaft) and its std.
  double shaft_fraction() const noexcept { return friction_.shaft_fraction(); }
  double shaft_fraction_std() const noexcept { return std::sqrt(shaft_fraction_var_); }
  /// The friction's learnt size relative to the config's (model/friction.hpp).
  double friction_scale() const noexcept { return friction_.friction_scale(); }
  /// The command delay the filter predicts with: plant.command_delay_ticks plus its learnt error
  /// (more or, down to none, less) [ticks, fractional], and the error's std.
  double command_delay() const noexcept { return delay_ + unstated_delay_; }
  double unstated_delay_std() const noexcept { return std::sqrt(unstated_delay_var_); }
  /// Every Reset from now on starts the delay, the friction structure and the friction's size from
  /// what an earlier run learnt, each where the config learns it at all (its std above 0, the
  /// friction model on; the carried std at most the config's, the size within this config's
  /// bounds); a size other than the config's exactly stops the first pushes. std::nullopt: from the
  /// config's priors. The caller checks that the prior's ts is the plant's.
  void set_learnt_prior(const std::optional<LearntPlant>& prior) noexcept {
    learnt_prior_ = prior;
    ApplyLearntPrior();  // learnt() gives it back even before the first Reset
  }
  /// What the estimator has learnt since Reset (or, where it learns nothing, what it assumes).
  LearntPlant learnt() const noexcept;
  /// The steps of d detected since Reset, and the last one's size [motor-1 command V].
  long changes() const noexcept { return changes_; }
  /// After a detected step: the exact update while its size's covariance settles (change_covariance).
  bool step_settling() const noexcept { return step_settling_; }
  /// The step detector's factor on its variance for the innovations' tick-to-tick correlation:
  /// (1 + rho) / (1 - rho), 1 for white innovations.
  double innovation_colour() const noexcept { return innovation_colour_; }
  double last_change() const noexcept { return last_change_; }
  /// Whether the last Update ran in the uncertain-input regime.
  bool input_uncertain() const noexcept { return uncertain_now_; }
  /// The innovation standard deviation sqrt(C P C' + V) of the tachometer, per region.
  double innovation_std(Region r) const noexcept { return regions_[Index(r)].tach_innovation_std; }
  const DiscreteScalarModel& model(Region r) const noexcept { return regions_[Index(r)].model; }
  const EstimatorConfig& config() const noexcept { return cfg_; }

 private:
  // The state is always held as [theta, w, d]; without fusion theta is not used.
  static constexpr int kTheta = 0, kW = 1, kD = 2;
  using Vec3 = Eigen::Vector3d;
  using Mat3 = Eigen::Matrix3d;
  static constexpr std::size_t Index(Region r) noexcept { return static_cast<std::size_t>(r); }

  // The filter's response to a unit step of d n ticks ago (n = 1 .. kMaxChangeWindow): the
  // tachometer innovations it made, and the error left in [w, d] after the n-th update.
  struct StepSignature {
    std::array<double, kMaxChangeWindow> innovation{};
    std::array<std::array<double, 2>, kMaxChangeWindow> error{};
  };
  struct RegionData {
    DiscreteScalarModel model;
    Mat3 A{Mat3::Identity()};
    Eigen::Matrix<double, 3, 2> Bu{Eigen::Matrix<double, 3, 2>::Zero()};
    Mat3 L{Mat3::Zero()};        // columns: tachometer, pos1, pos2 (unused columns zero)
    Mat3 P_post{Mat3::Zero()};   // steady-state posterior covariance
    Eigen::Vector2d tach_gain{Eigen::Vector2d::Zero()};
    double tach_innovation_std{};
    StepSignature step;
  };

  EstimatorEvent Step(const EstimatorSample& sample, double u1, double u2) noexcept;
  // A drive at its limit, both drives pushing, a drive braking while the speed changes
  // (predicted_change_ of this tick), or `stepped` (CommandStepped of this tick).
  bool InputUncertain(double u1, double u2, double v1, double v2, bool stepped) const noexcept;
  bool CommandStepped(double u1, double u2) const noexcept;
  // A change of the applied command moved the prediction by more than the innovations' noise.
  bool CommandMovedBeyondNoise(double move) const noexcept {
    return move > std::sqrt(std::max(innovation_var_, r2_(0)));
  }
  // A command change beyond the noise at the held innovation `onset` (1 or more ticks back) or the
  // tick after it, or inside the maps' bands before any loud innovation since: the surprise is the
  // change's.
  bool MovedBeforeSurprise(std::size_t onset) const noexcept;
  // The travel of motor i's command from `from` to `to` inside its drive's dead band (at the
  // friction's size), times the per-drive share 1 - f of the friction [V]: what the model predicts
  // no effect for, and a plant with a narrower band or its friction on the shaft feels.
  double BandTravel(int i, double from, double to) const noexcept;
  // The speed's variance from the delay's uncertainty in the last command change's effect.
  double LateChangeVariance() const noexcept;
  // The same at the learnt delay's std (0 with the delay not learnt): what the learners of the
  // friction add to their innovation variance.
  double CommandChangeDelayVariance() const noexcept;
  bool Braking(double u1, double u2, double w) const noexcept;
  void LearnShaftFraction(double innovation, double innovation_var) noexcept;
  void LearnUnstatedDelay(double innovation, double innovation_var) noexcept;
  void ScaleFriction(double u1, double u2) noexcept;
  void WidenFriction(double innovation, double h_f, double innovation_var) noexcept;
  void LearnFirstPush(double innovation, double innovation_var) noexcept;
  // Motor 1 alone pushes along the motion w (past its band).
  bool PushesAlong(double u1, double u2, double w) const noexcept;
  // Motor 1's push along the motion at command u1 with the friction at size k (motor 2 off), net of
  // the shaft's friction at speed w [motor-1 command V]. Leaves the friction at size k.
  double PushAt(double k, double u1, double w) noexcept;
  // Takes this tick's innovation into the step detector (after the update) and, on a detection,
  // moves the state by the estimated step.
  void DetectStep(double innovation, double S, double s) noexcept;
  // The step detector's hypotheses "d stepped n ticks ago" (n = 2 .. the held innovations).
  struct OnsetHypotheses {
    std::array<double, kMaxChangeWindow + 1> llr{}, size{}, var{};  // var: the size's variance
    std::array<bool, kMaxChangeWindow + 1> tested{};  // passed the settled and command-move tests
  };
  double CorrectByStep(const OnsetHypotheses& h, double best, double s) noexcept;
  // The command written `ago` ticks before the one passed to this Update.
  const std::array<double, 2>& Written(int ago) const noexcept;
  // The effective commands of `u` (the friction map blended over the regions with weight s).
  std::array<double, 2> EffectiveOf(const std::array<double, 2>& u, double s) const noexcept;
  static RegionData MakeRegion(const PlantConfig& plant, const EstimatorConfig& config, Region r, int n);
  double BlendWeight(double w) const noexcept;  // 1: positive region, 0: negative

  EstimatorConfig cfg_;
  FrictionModel friction_;
  std::array<RegionData, 2> regions_;
  std::array<RegionData, 2> uncertain_;  // the same designed for the uncertain input
  std::array<double, 2> u_lo_{}, u_hi_{};  // command limits per motor
  Mat3 W_uncertain_{Mat3::Zero()};
  std::array<double, kMaxChangeWindow> innovations_{};  // the step detector's, newest first
  int innovations_held_{0};
  static constexpr int kSettledTicks = 20;  // quiet ticks before a step's onset
  std::array<int, kMaxChangeWindow> quiet_before_{};  // the quiet run before each held innovation
  // What the change of the applied command moved each held innovation's prediction by, with its
  // travel inside the drives' dead bands (BandTravel) counted whole [V].
  std::array<double, kMaxChangeWindow> command_moves_{};
  std::array<double, kMaxChangeWindow> band_moves_{};  // ... that travel's part alone
  double command_move_{0.0};              // what the change moved this tick's prediction by
  double band_move_{0.0};                 // what its travel inside the bands would move it by
  int rest_run_{0};                       // consecutive samples at rest (d is held)
  std::array<double, 2> last_effective_{};  // the applied effective commands of the last prediction
  int quiet_run_{0};       // steady ticks with the innovation within 3 std, but for a lone one beyond
  bool loud_last_{false};  // the last innovation was beyond kQuietSigmas
  double innovation_var_{0.0};     // measured in the quiet ticks (EWMA), at least the design's
  double innovation_lag_{0.0};     // EWMA of nu_k nu_k-1 over consecutive quiet ticks
  int since_change_{0};            // ticks since the last detected step, up to kSettledTicks
  double innovation_colour_{1.0};  // (1 + rho) / (1 - rho), rho = lag / var in [0, kMaxLagCorrelation]
  long changes_{0};
  double last_change_{0.0};
  // After a detected step with change_covariance: the exact update until d's posterior variance is
  // back within kStepSettledShare of the steady state's.
  bool step_settling_{false};
  static constexpr double kStepSettledShare = 1.25;
  bool uncertain_now_{false};
  std::optional<LearntPlant> learnt_prior_;
  void ApplyLearntPrior() noexcept;
  // The widest friction size that leaves motor 1 a push past its band within its command limit.
  double WidestFrictionScale() const noexcept;
  int delay_{0};                                   // plant.command_delay_ticks
  double ts_{0.005};                               // plant.ts [s]
  static constexpr int kHistory = kMaxCommandDelayTicks + kMaxUnstatedDelayTicks + 2;
  std::array<std::array<double, 2>, kHistory> written_{};  // written commands, ring
  int written_head_{0};                            // the slot of the newest
  double unstated_delay_{0.0};                     // learnt [ticks]
  double unstated_delay_var_{0.0};
  double unstated_delay_regressor_{0.0};           // d x_pred(w) / d e of the last prediction
  // The largest tick-to-tick correlation of the innovations the detector allows for: it needs
  // at most twice the likelihood ratio of white innovations.
  static constexpr double kMaxLagCorrelation = 1.0 / 3.0;
  static constexpr double kQuietSigmas = 3.0;      // a quiet tick's innovation is within this [std]
  bool last_quiet_{false};                         // the last tick's sample was used and its innovation quiet
  // The share of loud samples (beyond kQuietSigmas) over about the last 1 / kLoudShareGain ticks:
  // noise alone makes 0.3 % of them loud, a model that is wrong for a while most.
  static constexpr double kLoudShareGain = 0.05;
  static constexpr double kPersistentLoudShare = 0.3;
  double loud_share_{0.0};
  std::array<double, 2> last_applied_{};  // the commands of the last prediction
  double shaft_fraction_prior_{0.0};
  int motion_run_{0};         // consecutive turning, certain, updated ticks of one motion sign
  double motion_sign_{0.0};
  // Ticks of one motion sign before d is read as the friction's size: d lags a reversal (the
  // friction's error flips with the motion), and a 4 Hz sine through zero reverses every 25 ticks.
  static constexpr int kSettledMotionTicks = 40;
  static constexpr double kFrictionSizeSigmas = 2.0;
  // ... and only while the shaft holds its speed (the predicted change of a tick within this, 1 V/s):
  // in an acceleration a drive's gain error, in proportion to the push, aids the motion as well.
  static constexpr double kSteadyChange = 0.005;
  double predicted_change_{0.0};  // the speed's change over the last prediction [V]
  double trend_{0.0};             // d's learnt change per tick [motor-1 command V]
  int since_command_move_{0};     // ticks since a command change moved the prediction beyond the noise
  static constexpr double kTrendFade = 0.9;      // the trend's factor per tick where it is not learnt
  static constexpr double kMaxTrendRate = 4.0;   // |d's trend| at most kMaxTrendRate * ts [motor-1 command V/s]
  double shaft_fraction_var_{0.0};
  // The variance of a friction's size above the config's (learnt from the braking ticks), its
  // std at Reset the family's spread of friction, and the last push along the motion of motor 1.
  static constexpr double kFrictionWidthStd = 0.3;
  static constexpr double kLearntDelayStd = 0.1;  // the delay's std below which it counts as learnt [ticks]
  // The share of the uncertain input's speed variance past which a late change takes the exact update.
  static constexpr double kLateChangeShare = 0.25;
  // A rotation whose sign the estimate knows: outside the motion-sign band by a margin [V].
  static constexpr double kRotationBand = 3.0 * FrictionModel::kMotionSignBand;
  static constexpr int kTurnedTicks = 5;  // one way, before a braking tick after a command step counts
  static constexpr int kSettledReversalTicks = 20;  // ticks after a reversal before the friction widens
  static_assert(kTurnedTicks <= kSettledReversalTicks, "turn_run_ counts up to kSettledReversalTicks");
  static constexpr double kWidthHeadroom = 0.8;     // the widest dead band, of motor 1's command limit
  double friction_width_var_{0.0};
  double last_push_u1_{0.0};
  int turn_run_{0};  // consecutive ticks turning (|w^| >= 0.2 V) one way, whatever the regime
  double turn_sign_{0.0};
  double shaft_fraction_regressor_{0.0};  // d x_pred(w) / d f of the last prediction; 0 when not braking
  // The first pushes' offset (LearnFirstPush): its variance (0 once done), its estimate, and
  // d x_pred(w) / d offset of the last prediction (0: no such push).
  double first_push_var_{0.0};
  double first_push_{0.0};  // the offset learnt, along the motion [motor-1 command V]
  double first_push_regressor_{0.0};
  double first_turn_sign_{0.0};  // the way the shaft first turned since Reset (0: not yet)
  int turning_ticks_{0};         // ticks turning since Reset
  double last_y_{std::numeric_limits<double>::quiet_NaN()};  // the last accepted tachometer sample
  double last_y_w_{};   // the speed estimate after that sample
  int n_{2};                        // states in use: 2 ([w, d]) or 3
  Mat3 W_{Mat3::Zero()};            // process noise (theta row/column zero without fusion)
  Vec3 r2_{Vec3::Zero()};           // measurement variances: tachometer, p1, p2
  Mat3 P0_{Mat3::Zero()};           // time-varying start
  Vec3 x_{Vec3::Zero()};
  Mat3 P_{Mat3::Zero()};            // posterior covariance
  double last_t_{std::numeric_limits<double>::quiet_NaN()};
  bool have_position_{false};
  std::array<std::int16_t, 2> last_raw_{};
  std::array<double, 2> unwrapped_{};  // counts since the position reference
  int consecutive_bad_{};
  long rejected_{};
  long reacquired_{};
  int reject_run_{};     // consecutive out-of-gate tachometer innovations of one sign
  int reject_sign_{};
  long missing_{};
  long stale_{};
  long position_rejected_{};
};

/// Reads the `estimator` section of config/rig.yaml; every key is optional (EstimatorConfig's
/// defaults) and every bad value is a ConfigError naming file:line:col and the key path.
EstimatorConfig ParseEstimatorConfig(const YamlNode& node);

}  // namespace rigmpc
