#pragma once
// The p-quantile of a sample by the nearest-rank rule (p = 1: the max); NaN for an empty sample.
#include <algorithm>
#include <cmath>
#include <vector>

namespace rigmpc::app {

inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())) - 1);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace rigmpc::app
