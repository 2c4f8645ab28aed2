#pragma once
// The p-quantile of a sample by the nearest-rank rule (p = 1: the max); `if_empty` for an empty
// sample (the benchmarks' counters take 0, the app's tables NaN: no data).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace rigmpc {

inline double Percentile(std::vector<double> v, double p, double if_empty) {
  if (v.empty()) return if_empty;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())) - 1);
  return v[std::min(i, v.size() - 1)];
}

/// counters[prefix + "median" + suffix], "p99" and "max" of `v` (0 for an empty sample), e.g. a
/// benchmark's counters: ("raw_", "_us") gives raw_median_us, raw_p99_us, raw_max_us.
template <class Counters>
void PutMedianP99Max(Counters& counters, const std::string& prefix, const std::vector<double>& v,
                     const std::string& suffix) {
  counters[prefix + "median" + suffix] = Percentile(v, 0.5, 0.0);
  counters[prefix + "p99" + suffix] = Percentile(v, 0.99, 0.0);
  counters[prefix + "max" + suffix] = Percentile(v, 1.0, 0.0);
}

}  // namespace rigmpc
