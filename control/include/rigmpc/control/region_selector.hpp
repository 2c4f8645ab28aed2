#pragma once
// The gain schedule's region (the models switch by the sign of the speed), picked from the
// measured speed with a small hysteresis so that tachometer noise around 0 V does not make the
// baselines' gains chatter. Real-time safe.

#include "rigmpc/model/plant_config.hpp"

namespace rigmpc {

class RegionSelector {
 public:
  /// hysteresis [V]: the region flips only once the speed is this far past zero.
  explicit RegionSelector(double hysteresis = 0.1) noexcept : hysteresis_(hysteresis) {}

  void Reset(double y0) noexcept { region_ = RegionOf(y0); }
  /// The region for this sample; returns true in `changed` when it flipped.
  Region Update(double y, bool& changed) noexcept {
    const Region before = region_;
    if (region_ == Region::kPositive && y < -hysteresis_) region_ = Region::kNegative;
    else if (region_ == Region::kNegative && y > hysteresis_) region_ = Region::kPositive;
    changed = region_ != before;
    return region_;
  }
  Region region() const noexcept { return region_; }

 private:
  double hysteresis_;
  Region region_{Region::kPositive};
};

constexpr int Index(Region r) noexcept { return static_cast<int>(r); }

}  // namespace rigmpc
