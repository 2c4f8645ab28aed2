#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "rigmpc/model/identify.hpp"

namespace rigmpc {
namespace {

struct Window {
  std::span<const double> t, y;
  double t0{}, du{};
};

// Residuals y - f and the Jacobian of f in (y0, A0, log tau).
double Evaluate(const Window& w, const Eigen::Vector3d& p, Eigen::VectorXd& r, Eigen::MatrixXd* jac) {
  const double y0 = p(0), A0 = p(1), tau = std::exp(p(2));
  for (std::size_t i = 0; i < w.t.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    const double s = w.t[i] - w.t0;
    if (s < 0) {
      r(k) = w.y[i] - y0;
      if (jac) jac->row(k) << 1.0, 0.0, 0.0;
      continue;
    }
    const double e = std::exp(-s / tau);
    r(k) = w.y[i] - (y0 + A0 * w.du * (1.0 - e));
    // d/d(log tau) of A0 du (1 - exp(-s/tau)) = -A0 du exp(-s/tau) s / tau.
    if (jac) jac->row(k) << 1.0, w.du * (1.0 - e), -A0 * w.du * e * s / tau;
  }
  return r.squaredNorm();
}

}  // namespace

std::string ModelName(int motor, int direction) {
  // Built by appending: GCC 12 warns falsely (-Wrestrict) on "G" + std::to_string(...).
  std::string name(1, 'G');
  name += static_cast<char>('0' + motor);
  name += direction > 0 ? '+' : '-';
  return name;
}

double FirstOrderStep(double t, double t0, double du, double A0, double tau, double y0) noexcept {
  if (t < t0) return y0;
  return y0 + A0 * du * (1.0 - std::exp(-(t - t0) / tau));
}

StepFit FitFirstOrderStep(std::span<const double> t, std::span<const double> y, double t0, double du) {
  if (t.size() != y.size()) throw std::invalid_argument("FitFirstOrderStep: t and y differ in size");
  if (du == 0.0 || !std::isfinite(du)) throw std::invalid_argument("FitFirstOrderStep: the step du must be nonzero");
  const std::size_t n = t.size();
  const auto after = static_cast<std::size_t>(std::count_if(t.begin(), t.end(), [t0](double ti) { return ti >= t0; }));
  if (after < 3 || n < 4) throw std::invalid_argument("FitFirstOrderStep: too few samples after the step");

  // Initial guess: y0 from the samples before the step, the final value from the last tenth, tau
  // from the area between the response and its final value (less noise-sensitive than 63 %).
  const std::size_t before = n - after;
  const std::size_t tail = std::max<std::size_t>(after / 10, 1);
  const double y_start = before > 0 ? std::accumulate(y.begin(), y.begin() + static_cast<long>(before), 0.0) / double(before) : y[0];
  const double y_end = std::accumulate(y.end() - static_cast<long>(tail), y.end(), 0.0) / double(tail);
  double area = 0;
  for (std::size_t i = before + 1; i < n; ++i) area += 0.5 * ((y_end - y[i]) + (y_end - y[i - 1])) * (t[i] - t[i - 1]);
  const double span = t[n - 1] - t0;
  double tau0 = std::abs(y_end - y_start) > 1e-12 ? area / (y_end - y_start) : span / 5;
  tau0 = std::clamp(tau0, 1e-3, std::max(span, 1e-3));

  Window w{t, y, t0, du};
  Eigen::Vector3d p(y_start, (y_end - y_start) / du, std::log(tau0));
  Eigen::VectorXd r(static_cast<Eigen::Index>(n)), r_try(static_cast<Eigen::Index>(n));
  Eigen::MatrixXd J(static_cast<Eigen::Index>(n), 3);
  double cost = Evaluate(w, p, r, &J);
  double lambda = 1e-3;
  StepFit fit;
  for (int it = 0; it < 200; ++it) {
    fit.iterations = it + 1;
    const Eigen::Matrix3d JtJ = J.transpose() * J;
    const Eigen::Vector3d g = J.transpose() * r;
    bool improved = false;
    while (lambda < 1e12) {
      Eigen::Matrix3d M = JtJ;
      M.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-12);
      const Eigen::Vector3d step = M.ldlt().solve(g);
      Eigen::Vector3d p_try = p + step;
      p_try(2) = std::clamp(p_try(2), std::log(1e-4), std::log(1e4));
      const double cost_try = Evaluate(w, p_try, r_try, nullptr);
      if (std::isfinite(cost_try) && cost_try < cost) {
        const double rel = (cost - cost_try) / std::max(cost, 1e-300);
        const double step_norm = step.cwiseAbs().maxCoeff();
        p = p_try;
        cost = Evaluate(w, p, r, &J);
        lambda = std::max(lambda / 3, 1e-12);
        improved = true;
        if (rel < 1e-12 || step_norm < 1e-10) fit.converged = true;
        break;
      }
      lambda *= 4;
    }
    if (!improved) {  // no descent direction left: at the minimum to working precision
      fit.converged = true;
      break;
    }
    if (fit.converged) break;
  }

  fit.y0 = p(0);
  fit.A0 = p(1);
  fit.tau = std::exp(p(2));
  const double mean = std::accumulate(y.begin(), y.end(), 0.0) / double(n);
  double ss_tot = 0;
  for (double v : y) ss_tot += (v - mean) * (v - mean);
  fit.r2 = ss_tot > 0 ? 1.0 - cost / ss_tot : 0.0;
  fit.rmse = std::sqrt(cost / double(n));
  return fit;
}

std::vector<IdentifiedStep> IdentifySteps(const IdentLog& log, const StepSearchOptions& opt) {
  std::vector<IdentifiedStep> found;
  const std::size_t n = log.size();
  if (n < 4) return found;
  for (int motor = 1; motor <= 2; ++motor) {
    if (opt.motor != 0 && opt.motor != motor) continue;
    const std::vector<double>& u = log.u(motor);
    const std::vector<double>& other = log.u(3 - motor);
    std::vector<std::size_t> changes;  // rows where the command differs from the row before
    for (std::size_t k = 1; k < n; ++k)
      if (std::abs(u[k] - u[k - 1]) > 1e-9) changes.push_back(k);
    for (std::size_t j = 0; j < changes.size(); ++j) {
      const std::size_t c = changes[j];
      const std::size_t seg_start = j > 0 ? changes[j - 1] : 0;
      const std::size_t seg_end = j + 1 < changes.size() ? changes[j + 1] : n;
      const double u0 = u[c - 1];
      const double du = u[c] - u0;
      if (std::abs(du) > opt.max_step || std::abs(u0) < 1e-9) continue;
      if (log.t[c] - log.t[seg_start] < opt.min_hold || log.t[seg_end - 1] - log.t[c] < opt.min_hold) continue;
      const auto [lo, hi] = std::minmax_element(other.begin() + static_cast<long>(seg_start),
                                                other.begin() + static_cast<long>(seg_end));
      if (*hi - *lo > 1e-9) continue;  // the other motor moved: not a single-motor experiment
      std::size_t first = c;
      while (first > seg_start && log.t[c] - log.t[first - 1] <= opt.pre_window) --first;
      if (first == c) continue;
      const double y_before = std::accumulate(log.y.begin() + static_cast<long>(first),
                                              log.y.begin() + static_cast<long>(c), 0.0) / double(c - first);
      if (std::abs(y_before) < opt.min_speed) continue;
      const int direction = y_before > 0 ? +1 : -1;
      if (opt.direction != 0 && opt.direction != direction) continue;

      IdentifiedStep s;
      s.motor = motor;
      s.t_step = log.t[c];
      s.du = du;
      s.first = first;
      s.last = seg_end;
      const std::span<const double> tw(log.t.data() + first, seg_end - first);
      const std::span<const double> yw(log.y.data() + first, seg_end - first);
      s.fit = FitFirstOrderStep(tw, yw, s.t_step, du);
      s.model.name = ModelName(motor, direction);
      s.model.A0 = s.fit.A0;
      s.model.tau = s.fit.tau;
      s.model.op_command = u0;
      s.model.op_speed = s.fit.y0;
      found.push_back(s);
    }
  }
  std::stable_sort(found.begin(), found.end(),
                   [](const IdentifiedStep& a, const IdentifiedStep& b) { return a.t_step < b.t_step; });
  return found;
}

}  // namespace rigmpc
