#include "plotting.hpp"

#include <gnuplot-iostream.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace rigmpc::app {
namespace {

// gnuplot single-quoted strings: a quote is written twice.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

}  // namespace

void PlotPanels(const std::string& path, const std::string& title, const std::vector<Panel>& panels,
                const PlotOptions& options) {
  if (panels.empty()) throw std::invalid_argument("PlotPanels: no panels");
  for (const Panel& p : panels)
    for (const Series& s : p.series)
      if (s.x.size() != s.y.size()) throw std::invalid_argument("PlotPanels: series '" + s.label + "' x/y sizes differ");
  const std::string tmp = path + ".tmp";
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  {
    Gnuplot gp("gnuplot");
    const int height = options.panel_height * static_cast<int>(panels.size()) + 60;
    gp << "set terminal pngcairo noenhanced size " << options.width << "," << height << " font 'sans,10'\n";
    gp << "set output " << Quote(tmp) << "\n";
    gp << "set datafile missing 'nan'\n";
    gp << "set grid\nset key outside right top\n";
    gp << "set multiplot layout " << panels.size() << ",1 title " << Quote(title) << "\n";
    for (const Panel& p : panels) {
      gp << "set ylabel " << Quote(p.ylabel) << "\nset xlabel " << Quote(p.xlabel) << "\n";
      // gnuplot rejects a data block without a finite point: such series are left out.
      std::vector<const Series*> drawn;
      for (const Series& s : p.series)
        for (std::size_t k = 0; k < s.x.size(); ++k)
          if (std::isfinite(s.x[k]) && std::isfinite(s.y[k])) {
            drawn.push_back(&s);
            break;
          }
      if (drawn.empty()) {
        gp << "set label 1 'no data' at graph 0.5, graph 0.5 center\nset xrange [0:1]\nset yrange [0:1]\n"
              "plot NaN notitle\nunset label 1\n";
        continue;
      }
      // A single abscissa or ordinate (one event, a constant) would make gnuplot warn: pad it.
      for (const bool is_x : {true, false}) {
        double lo = INFINITY, hi = -INFINITY;
        for (const Series* s : drawn)
          for (double v : is_x ? s->x : s->y)
            if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
        const char* axis = is_x ? "x" : "y";
        if (hi - lo > 1e-12 * std::max(1.0, std::abs(hi))) gp << "set autoscale " << axis << "\n";
        else gp << "set " << axis << "range [" << lo - 1.0 << ":" << hi + 1.0 << "]\n";
      }
      gp << "plot ";
      for (std::size_t i = 0; i < drawn.size(); ++i)
        gp << (i ? ", " : "") << "'-' using 1:2 with " << drawn[i]->style << " title " << Quote(drawn[i]->label);
      gp << "\n";
      for (const Series* s : drawn) {
        std::vector<std::pair<double, double>> pts;
        pts.reserve(s->x.size());
        for (std::size_t k = 0; k < s->x.size(); ++k) pts.emplace_back(s->x[k], s->y[k]);
        gp.send1d(pts);
      }
    }
    gp << "unset multiplot\nset output\n";
  }  // gnuplot exits here: the file is complete
  if (!std::filesystem::exists(tmp, ec) || std::filesystem::file_size(tmp, ec) == 0)
    throw std::runtime_error(path + ": gnuplot wrote no image");
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path + ": " + ec.message());
}

}  // namespace rigmpc::app
