// The "kalman" part of `rigmpc design`: the steady-state Kalman gain of the speed estimator
// (estimator/, docs/estimator.md). "kalman": {"L": [L_w, L_d]} (docs/design.md) is the positive
// region's tachometer gain; the rest documents the design: both regions, the noise covariances,
// the innovation std, the closed-loop filter poles and, under "position_fusion", the same design
// with the two position sensors fused (states [theta, w, d], measurements [y, p1, p2]).
#include <complex>

#include "design_json.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"

namespace rigmpc::app {
namespace {

nlohmann::json Matrix(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json Vector(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

nlohmann::json RegionJson(const KalmanDesign& k) {
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(k.A.rows(), k.A.cols());
  const Eigen::VectorXcd poles = ((I - k.L * k.C) * k.A).eigenvalues();
  nlohmann::json p = nlohmann::json::array();
  for (Eigen::Index i = 0; i < poles.size(); ++i)
    p.push_back({{"re", poles(i).real()}, {"im", poles(i).imag()}, {"abs", std::abs(poles(i))}});
  nlohmann::json j;
  j["L"] = k.L.cols() == 1 ? Vector(k.L.col(0)) : Matrix(k.L);
  j["A"] = Matrix(k.A);
  j["Bu"] = Matrix(k.Bu);
  j["C"] = Matrix(k.C);
  j["W"] = Matrix(k.W);
  j["V"] = Matrix(k.V);
  j["P"] = Matrix(k.P);
  j["innovation_std"] = Vector(k.innovation_std);
  j["filter_poles"] = p;
  return j;
}

nlohmann::json DesignFor(const PlantConfig& plant, const EstimatorConfig& c) {
  const KalmanDesign pos = DesignKalman(plant, c, Region::kPositive);
  nlohmann::json j = RegionJson(pos);
  j["region"] = "positive";
  j["negative"] = RegionJson(DesignKalman(plant, c, Region::kNegative));
  return j;
}

nlohmann::json KalmanJson(const RigConfigFile& cfg) {
  const EstimatorConfig c =
      cfg.root.Has("estimator") ? ParseEstimatorConfig(cfg.root["estimator"]) : EstimatorConfig{};
  EstimatorConfig speed_only = c, fused = c;
  speed_only.position.enabled = false;
  fused.position.enabled = true;
  nlohmann::json j = DesignFor(cfg.plant, speed_only);
  j["states"] = {"w", "d"};
  j["measurements"] = {"y"};
  j["d_units"] = "motor-1 command V (x+ = A x + Bu u with d entering like u1)";
  j["noise"] = {{"measurement_std", c.measurement_std},
                {"speed_process_std", c.speed_process_std},
                {"disturbance_process_std", c.disturbance_process_std}};
  j["gain_mode"] = c.gain == KalmanGainMode::kSteadyState ? "steady_state" : "time_varying";
  j["outlier_sigmas"] = c.outlier_sigmas;
  j["fault_after_rejections"] = c.fault_after_rejections;
  j["region_blend"] = c.region_blend;
  nlohmann::json f = DesignFor(cfg.plant, fused);
  f["states"] = {"theta", "w", "d"};
  f["measurements"] = {"y", "p1", "p2"};
  f["enabled"] = c.position.enabled;
  f["counts_per_volt_second"] = c.position.counts_per_volt_second;
  f["signs"] = {c.position.signs[0], c.position.signs[1]};
  f["noise_counts"] = c.position.noise_counts;
  j["position_fusion"] = f;
  return j;
}

const DesignPart kPart{"kalman", &KalmanJson};

}  // namespace
}  // namespace rigmpc::app
