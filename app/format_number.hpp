#pragma once
// A number for the terminal: fixed to `prec` decimals, "-" for NaN (a metric that does not exist).
#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>

namespace rigmpc::app {

inline std::string Num(double v, int prec = 3) {
  if (std::isnan(v)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}

}  // namespace rigmpc::app
