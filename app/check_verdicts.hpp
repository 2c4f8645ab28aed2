#pragma once
// What `rigmpc check` concludes from the samples of its bench (check_bench.hpp): the rows of its
// table, and the verdict on one motor pulse from the tachometer and both position counters.

#include <span>
#include <string>

#include "check_bench.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"

namespace rigmpc::app {

enum class Verdict { kPass, kFail, kNotRun };

struct Row {
  std::string check;
  Verdict verdict{Verdict::kNotRun};
  std::string seen;    // what was seen, and on a failure why
};

/// printf with up to four numbers.
std::string Fmt(const char* format, double a, double b = 0, double c = 0, double d = 0);
/// "0x10"
std::string NodeId(int id);

/// Least-squares slope of the tachometer's fresh samples [V/s]; NaN with fewer than 4 of them.
double Slope(std::span<const CheckSample> s);

/// What a pulse did to the shaft.
struct Motion {
  double peak{};        // the tachometer's value of largest magnitude [V]
  double integral{};    // of the tachometer [V s]
  long dpos1{}, dpos2{};
};
Motion MotionOf(std::span<const CheckSample> s, double ts);

/// The verdict on a pulse of `motor` in `direction`: the shaft's direction from the counters (with
/// their configured signs), the tachometer against it, the counters against their configured signs
/// and resolution. The row's text says what was seen and, on a failure, what is wrong.
Row JudgePulse(const std::string& name, int motor, int direction, double pulse, double pulse_time, const Motion& m,
               const PositionFusionConfig& pos);

}  // namespace rigmpc::app
