#pragma once
// Where a controller's misses over a plant family lie (`rigmpc robustness`'s "where ... misses"):
// for each requirement it fails on some plant, its pass rate over the plants grouped by each knob of
// the family, and the steps that are past the overshoot bound on the most plants. A knob that tells
// the passing plants from the failing ones (a delay, less friction than the config's) is the
// structure the controller is sensitive to.
//
// Grouping: only the plants that carry the knob with a finite value (every sample; a corner where
// its `set` names it). A knob with at most kMaxValueGroups distinct values over them gets a group
// per value ("= 1"); any other is split at its median m ("< 0.98", ">= 0.98"), or, where m is the
// smallest value (more than half the plants share it), at "<= m" and "> m". A knob's spread is its
// groups' largest pass rate less their smallest; knobs with one group are left out. Knobs rank by
// the chi-square of their groups x (pass, fail) table: how far the groups' pass rates are from one
// rate, weighed by their sizes, so that a knob of two one-plant groups does not top one that splits
// five hundred plants 65 % against 16 %.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "rigmpc/harness/robustness.hpp"
#include "rigmpc/model/plant_family.hpp"

namespace rigmpc {

struct KnobGroup {
  std::string label;  // "= 1", "< 0.98", ">= 0.98", "<= 0", "> 0"
  double at{};        // the value or the threshold of the label, unrounded
  std::size_t plants{};
  double pass_rate{};  // 0 .. 1
};

struct KnobSplit {
  std::string knob;
  std::vector<KnobGroup> groups;  // ascending values
  double spread{};                // largest pass rate less smallest
  double chi_square{};            // of the groups x (pass, fail) table: the ranking
};

struct StepMiss {
  std::string scenario;
  double from{}, to{};   // [V]
  double t{};            // [s]
  std::size_t plants{};  // the plants where this step is past the overshoot bound
};

struct FailureAttribution {
  // Requirement -> its knob splits, the largest chi-square first; only requirements some plant fails.
  std::map<std::string, std::vector<KnobSplit>> by_requirement;
  std::vector<StepMiss> overshoot_steps;  // the most plants first; only steps past the bound somewhere
};

inline constexpr std::size_t kMaxValueGroups = 3;

/// The attribution of `controller`'s verdicts in `result` over `family`'s plants.
FailureAttribution AttributeFailures(const PlantFamily& family, const RobustnessResult& result,
                                     const std::string& controller);

}  // namespace rigmpc
