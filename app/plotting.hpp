#pragma once
// Multi-panel PNG plots of time series through gnuplot (gnuplot-iostream), shared by the
// subcommands that draw (`rigmpc compare`, `rigmpc run`):
//   PlotPanels("out/run.png", "step 0 -> 6",
//              {{"speed [V]", {{"r", t, r}, {"y", t, y}}}, {"command [V]", {{"u1", t, u1}}}});
// Panels stack vertically and share the x axis label of the last one. Not real-time: it forks
// gnuplot and writes a file.
#include <string>
#include <vector>

namespace rigmpc::app {

struct Series {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
  std::string style{"lines"};   // gnuplot's "with": lines, points, linespoints, steps, ...
};

struct Panel {
  std::string ylabel;
  std::vector<Series> series;
  std::string xlabel{"t [s]"};
};

struct PlotOptions {
  int width{1400};              // [px]
  int panel_height{320};        // [px] per panel
};

/// Writes the PNG at `path` (through path + ".tmp", renamed when gnuplot is done). NaN values
/// leave gaps. Throws std::runtime_error when gnuplot cannot be run or writes nothing.
void PlotPanels(const std::string& path, const std::string& title, const std::vector<Panel>& panels,
                const PlotOptions& options = {});

}  // namespace rigmpc::app
