#include "identify_plots.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "plotting.hpp"

namespace rigmpc::app {
namespace {

std::string Fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

// The step window in shifted coordinates (t - t0, y - y0): measured and fitted.
Panel ShiftedPanel(const IdentLog& log, const IdentifiedStep& s) {
  Series measured{"measured " + s.model.name + Fmt(", step %+.3f V", s.du), {}, {}, "lines"};
  Series fitted{Fmt("fit: %.2f / (%.3f s + 1), R^2 %.4f", s.model.A0, s.model.tau, s.fit.r2), {}, {}, "lines lw 2"};
  for (std::size_t k = s.first; k < s.last; ++k) {
    const double t = log.t[k] - s.t_step;
    measured.x.push_back(t);
    measured.y.push_back(log.y[k] - s.fit.y0);
    fitted.x.push_back(t);
    fitted.y.push_back(FirstOrderStep(log.t[k], s.t_step, s.du, s.fit.A0, s.fit.tau, s.fit.y0) - s.fit.y0);
  }
  Panel p{s.model.name + Fmt(": speed - %.3f V [V]", s.fit.y0), {measured, fitted}, "t - t_step [s]"};
  return p;
}

}  // namespace

std::string StepFileStem(const std::string& model_name) {
  std::string s = model_name;
  for (char& ch : s) ch = ch == '+' ? 'p' : (ch == '-' ? 'm' : ch);
  return s;
}

std::string PlotStaticCharacteristic(const std::string& dir, const StaticCharacteristic& sc) {
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/static_motor" + std::to_string(sc.motor) + ".png";
  Series rest{"from rest", {}, {}, "linespoints pt 7 ps 0.6"};
  Series motion{"from motion", {}, {}, "linespoints pt 5 ps 0.6"};
  for (const StaticPoint& p : sc.points) {
    rest.x.push_back(p.command);
    rest.y.push_back(p.speed_from_rest);
    motion.x.push_back(p.command);
    motion.y.push_back(p.speed_from_motion);
  }
  const std::string title =
      "Static characteristic, motor " + std::to_string(sc.motor) +
      Fmt(": breakaway from rest at +%.2f / -%.2f V, ", sc.breakaway_positive, sc.breakaway_negative) +
      Fmt("keeps moving down to +%.2f / -%.2f V, ", sc.hold_positive, sc.hold_negative) +
      Fmt("saturation %+.2f / %+.2f V", sc.max_speed, sc.min_speed);
  PlotOptions options;
  options.width = 1200;
  options.panel_height = 640;
  PlotPanels(path, title, {Panel{"steady speed [V]", {rest, motion}, "command [V]"}}, options);
  return path;
}

std::string PlotStepFit(const std::string& dir, const IdentLog& log, const IdentifiedStep& s) {
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/step_" + StepFileStem(s.model.name) + ".png";
  Series y{"speed", log.t, log.y, "lines"};
  Series fit{"fitted model", {}, {}, "lines lw 2"};
  for (std::size_t k = s.first; k < s.last; ++k) {
    fit.x.push_back(log.t[k]);
    fit.y.push_back(FirstOrderStep(log.t[k], s.t_step, s.du, s.fit.A0, s.fit.tau, s.fit.y0));
  }
  Series u{"command u" + std::to_string(s.motor), log.t, log.u(s.motor), "steps"};
  const std::string title = "Step experiment " + s.model.name +
                            Fmt(": operating point (%.3f V, %.3f V), ", s.model.op_command, s.model.op_speed) +
                            Fmt("G(s) = %.2f / (%.3f s + 1)", s.model.A0, s.model.tau);
  PlotPanels(path, title, {Panel{"speed [V]", {y, fit}}, Panel{"command [V]", {u}}, ShiftedPanel(log, s)});
  return path;
}

std::string PlotStepFits(const std::string& dir, const std::vector<const IdentLog*>& logs,
                         const std::vector<IdentifiedStep>& steps) {
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/step_fits.png";
  std::vector<Panel> panels;
  for (std::size_t i = 0; i < steps.size() && i < logs.size(); ++i) panels.push_back(ShiftedPanel(*logs[i], steps[i]));
  PlotOptions options;
  options.panel_height = 280;
  PlotPanels(path, "Step responses and the fitted first-order models (shifted coordinates)", panels, options);
  return path;
}

}  // namespace rigmpc::app
