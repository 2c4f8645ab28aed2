#pragma once
// The p-quantile of a sample by the nearest-rank rule (p = 1: the max); `if_empty` for an empty
// sample (the benchmarks' counters take 0, the app's tables NaN: no data).
#include <algorithm>
#include <cmath>
#include <vector>

namespace rigmpc {

inline double Percentile(std::vector<double> v, double p, double if_empty) {
  if (v.empty()) return if_empty;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())) - 1);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace rigmpc
