#include "rigmpc/harness/robustness_attribution.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <tuple>

namespace rigmpc {
namespace {

std::string Short(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// The plants (indices) carrying `knob` with a finite value, and that value.
std::vector<std::pair<std::size_t, double>> Carriers(const PlantFamily& family, const std::string& knob) {
  std::vector<std::pair<std::size_t, double>> out;
  for (std::size_t i = 0; i < family.plants.size(); ++i) {
    const auto it = family.plants[i].knobs.find(knob);
    if (it != family.plants[i].knobs.end() && std::isfinite(it->second)) out.emplace_back(i, it->second);
  }
  return out;
}

// A group of a knob's values: one value, or one side of a threshold.
struct Bin {
  enum class Kind { kEqual, kBelow, kAtOrAbove, kAtOrBelow, kAbove } kind;
  double at;
  std::string label;
  bool Holds(double v) const {
    switch (kind) {
      case Kind::kEqual:
        return v == at;
      case Kind::kBelow:
        return v < at;
      case Kind::kAtOrAbove:
        return v >= at;
      case Kind::kAtOrBelow:
        return v <= at;
      case Kind::kAbove:
        return v > at;
    }
    return false;
  }
};

// A bin per value for a few values, else the two sides of the median; where the median is the
// smallest value (more than half the plants share it), the split is at it from above.
std::vector<Bin> Bins(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  std::vector<double> distinct = values;
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<Bin> bins;
  if (distinct.size() <= kMaxValueGroups) {
    for (double v : distinct) bins.push_back({Bin::Kind::kEqual, v, "= " + Short(v)});
    return bins;
  }
  const std::size_t n = values.size();
  const double m = n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  if (m == values.front())
    return {{Bin::Kind::kAtOrBelow, m, "<= " + Short(m)}, {Bin::Kind::kAbove, m, "> " + Short(m)}};
  return {{Bin::Kind::kBelow, m, "< " + Short(m)}, {Bin::Kind::kAtOrAbove, m, ">= " + Short(m)}};
}

// Pearson's chi-square of the groups x (pass, fail) table, from each group's (plants, passing),
// against independence: 0 where every carrier passes or every one fails.
double ChiSquare(const std::vector<std::pair<std::size_t, std::size_t>>& counts) {
  double n = 0.0, ok = 0.0;
  for (const auto& [ng, okg] : counts) {
    n += static_cast<double>(ng);
    ok += static_cast<double>(okg);
  }
  const double p = n > 0 ? ok / n : 0.0;
  if (p <= 0.0 || p >= 1.0) return 0.0;
  double chi = 0.0;
  for (const auto& [ng, okg] : counts) {
    const double dev = static_cast<double>(okg) - p * static_cast<double>(ng);
    chi += dev * dev / (static_cast<double>(ng) * p * (1.0 - p));
  }
  return chi;
}

KnobSplit Split(const PlantFamily& family, const std::map<std::size_t, bool>& passed, const std::string& knob) {
  KnobSplit split{knob, {}, 0.0, 0.0};
  const auto carriers = Carriers(family, knob);
  std::vector<double> values;
  for (const auto& [plant, v] : carriers)
    if (passed.count(plant)) values.push_back(v);
  if (values.empty()) return split;
  std::vector<std::pair<std::size_t, std::size_t>> counts;  // (plants, passing) per group
  double best = 0.0, worst = 1.0;
  for (const Bin& b : Bins(values)) {
    std::size_t n = 0, ok = 0;
    for (const auto& [plant, v] : carriers) {
      const auto it = passed.find(plant);
      if (it == passed.end() || !b.Holds(v)) continue;
      ++n;
      ok += it->second ? 1 : 0;
    }
    if (n == 0) continue;
    const double rate = static_cast<double>(ok) / static_cast<double>(n);
    split.groups.push_back({b.label, b.at, n, rate});
    counts.emplace_back(n, ok);
    best = std::max(best, rate);
    worst = std::min(worst, rate);
  }
  split.spread = split.groups.size() > 1 ? best - worst : 0.0;
  split.chi_square = ChiSquare(counts);
  return split;
}

std::vector<StepMiss> OvershootSteps(const RobustnessResult& result, const std::string& controller) {
  std::map<std::tuple<std::string, double, double, double>, std::set<std::size_t>> past;
  for (const RobustnessRun& r : result.runs) {
    if (r.controller != controller) continue;
    for (const StepMetric& s : r.metrics.steps)
      if (!WithinOvershootBound(s)) past[{r.scenario, s.t, s.from, s.to}].insert(r.plant);
  }
  std::vector<StepMiss> out;
  for (const auto& [key, plants] : past) {
    const auto& [scenario, t, from, to] = key;
    out.push_back({.scenario = scenario, .from = from, .to = to, .t = t, .plants = plants.size()});
  }
  std::stable_sort(out.begin(), out.end(), [](const StepMiss& a, const StepMiss& b) { return a.plants > b.plants; });
  return out;
}

}  // namespace

FailureAttribution AttributeFailures(const PlantFamily& family, const RobustnessResult& result,
                                     const std::string& controller) {
  FailureAttribution out;
  std::set<std::string> knobs;
  for (const FamilyPlant& p : family.plants)
    for (const auto& [k, v] : p.knobs) knobs.insert(k);
  for (const std::string& req : RequirementNames()) {
    std::map<std::size_t, bool> passed;
    bool any_failed = false;
    for (const RobustnessVerdict& v : result.verdicts) {
      if (v.controller != controller) continue;
      passed[v.plant] = v.pass.at(req);
      any_failed = any_failed || !v.pass.at(req);
    }
    if (!any_failed) continue;
    std::vector<KnobSplit>& splits = out.by_requirement[req];
    for (const std::string& k : knobs) {
      KnobSplit s = Split(family, passed, k);
      if (s.groups.size() > 1) splits.push_back(std::move(s));
    }
    std::stable_sort(splits.begin(), splits.end(),
                     [](const KnobSplit& a, const KnobSplit& b) { return a.chi_square > b.chi_square; });
  }
  out.overshoot_steps = OvershootSteps(result, controller);
  return out;
}

}  // namespace rigmpc
