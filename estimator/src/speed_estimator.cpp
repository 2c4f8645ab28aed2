#include "rigmpc/estimator/speed_estimator.hpp"

#include <cmath>
#include <stdexcept>

#include "rigmpc/model/riccati.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

SpeedEstimator::SpeedEstimator(const PlantConfig& plant, const EstimatorConfig& config)
    : cfg_(config), friction_(plant, config.friction_smoothing) {
  if (!(cfg_.measurement_std > 0) || !(cfg_.speed_process_std >= 0) || !(cfg_.disturbance_process_std > 0))
    throw std::invalid_argument("SpeedEstimator: noise standard deviations must be positive");
  for (Region r : {Region::kPositive, Region::kNegative}) {
    RegionData& d = regions_[static_cast<int>(r)];
    d.model = Discretize(CombinedModel(plant, r), plant.ts);
    d.A << d.model.Ad, d.model.Bd(0), 0.0, 1.0;
    Eigen::MatrixXd C(1, 2), W = Eigen::MatrixXd::Zero(2, 2), V(1, 1);
    C << 1.0, 0.0;
    W.diagonal() << std::pow(cfg_.speed_process_std, 2), std::pow(cfg_.disturbance_process_std, 2);
    V << std::pow(cfg_.measurement_std, 2);
    const KalmanGain k = SteadyStateKalman(d.A, C, W, V);
    d.L = k.L.col(0);
    d.innovation_std = std::sqrt(k.P(0, 0) + V(0, 0));
  }
}

void SpeedEstimator::Reset(double speed, double disturbance) noexcept {
  x_ << speed, disturbance;
  consecutive_bad_ = 0;
  rejected_ = 0;
  missing_ = 0;
}

EstimatorEvent SpeedEstimator::Update(double y, bool valid, double u1, double u2) noexcept {
  const RegionData& reg = regions_[static_cast<int>(region())];
  double v1 = u1, v2 = u2;
  if (cfg_.friction_model) {
    v1 -= friction_.Offset(0, x_(0));
    v2 -= friction_.Offset(1, x_(0));
  }
  const Eigen::Vector2d x_pred{reg.A(0, 0) * x_(0) + reg.A(0, 1) * x_(1) + reg.model.Bd(0) * v1 +
                                   reg.model.Bd(1) * v2,
                               x_(1)};
  x_ = x_pred;
  if (!valid || !std::isfinite(y)) {
    ++missing_;
    ++consecutive_bad_;
    return EstimatorEvent::kPredictedOnly;
  }
  const double innovation = y - x_pred(0);
  if (std::abs(innovation) > cfg_.outlier_sigmas * reg.innovation_std) {
    ++rejected_;
    ++consecutive_bad_;
    return EstimatorEvent::kRejected;
  }
  consecutive_bad_ = 0;
  x_ = x_pred + reg.L * innovation;
  return EstimatorEvent::kUpdated;
}

EstimatorConfig ParseEstimatorConfig(const YamlNode& n) {
  n.CheckKeys({"measurement_std", "speed_process_std", "disturbance_process_std", "outlier_sigmas",
               "fault_after_rejections", "friction_smoothing"});
  EstimatorConfig c;
  c.measurement_std = ReadPositive(n, "measurement_std");
  c.speed_process_std = ReadPositive(n, "speed_process_std");
  c.disturbance_process_std = ReadPositive(n, "disturbance_process_std");
  c.outlier_sigmas = ReadInRange(n, "outlier_sigmas", 1.0, 1000.0);
  c.fault_after_rejections = static_cast<int>(ReadInRange(n, "fault_after_rejections", 1, 100000));
  c.friction_smoothing = ReadPositive(n, "friction_smoothing");
  return c;
}

}  // namespace rigmpc
