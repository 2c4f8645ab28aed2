#pragma once
// Kalman filter of the shaft speed w and an input disturbance d (DESIGN.md, estimator/).
//
// Model, per region of the gain schedule (sign of the speed):
//   w[k+1] = Ad w[k] + Bd1 (u1[k] - phi1 + d[k]) + Bd2 (u2[k] - phi2),   d[k+1] = d[k] + noise,
//   y[k] = w[k] + v[k].
// d is in motor-1 command volts: the command motor 1 would need to cancel it. A brake command of b V
// shows up as d = -b (while moving forward). phi_i is the friction model (model/friction.hpp) when
// it is enabled; otherwise d also carries the friction offset.
//
// Update() is real-time safe: no allocation, no exception.

#include <Eigen/Dense>
#include <array>
#include <cstdint>

#include "rigmpc/model/friction.hpp"
#include "rigmpc/model/linear_model.hpp"
#include "rigmpc/model/plant_config.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

struct EstimatorConfig {
  double measurement_std{0.011};       // tachometer noise incl. quantization [V]
  double speed_process_std{0.004};     // per tick [V]
  double disturbance_process_std{0.02};// per tick [motor-1 command V]
  double outlier_sigmas{6.0};          // innovations beyond this many standard deviations are rejected
  int fault_after_rejections{20};      // consecutive rejected or missing samples that make a sensor fault
  bool friction_model{false};          // subtract the friction model from the commands
  double friction_smoothing{0.1};      // [V] of speed
};

enum class EstimatorEvent : std::uint8_t { kUpdated, kPredictedOnly, kRejected };

class SpeedEstimator {
 public:
  /// Precomputes the steady-state gains of both regions; throws on a bad config.
  SpeedEstimator(const PlantConfig& plant, const EstimatorConfig& config);

  void Reset(double speed, double disturbance = 0.0) noexcept;
  /// One tick: predict with the commands applied since the last tick, then correct with y if valid.
  EstimatorEvent Update(double y, bool valid, double u1_prev, double u2_prev) noexcept;

  double speed() const noexcept { return x_(0); }
  double disturbance() const noexcept { return x_(1); }
  Region region() const noexcept { return RegionOf(x_(0)); }
  bool sensor_fault() const noexcept { return consecutive_bad_ >= cfg_.fault_after_rejections; }
  long rejected() const noexcept { return rejected_; }
  long missing() const noexcept { return missing_; }
  /// The steady-state gain [L_w, L_d] of a region.
  const Eigen::Vector2d& gain(Region r) const noexcept { return regions_[static_cast<int>(r)].L; }
  /// The innovation standard deviation sqrt(C P C' + V) of a region.
  double innovation_std(Region r) const noexcept { return regions_[static_cast<int>(r)].innovation_std; }
  const DiscreteScalarModel& model(Region r) const noexcept { return regions_[static_cast<int>(r)].model; }
  const EstimatorConfig& config() const noexcept { return cfg_; }

 private:
  struct RegionData {
    DiscreteScalarModel model;
    Eigen::Matrix2d A;   // augmented [[Ad, Bd1], [0, 1]]
    Eigen::Vector2d L;
    double innovation_std{};
  };

  EstimatorConfig cfg_;
  FrictionModel friction_;
  std::array<RegionData, 2> regions_;
  Eigen::Vector2d x_{Eigen::Vector2d::Zero()};
  int consecutive_bad_{};
  long rejected_{};
  long missing_{};
};

EstimatorConfig ParseEstimatorConfig(const YamlNode& node);

}  // namespace rigmpc
