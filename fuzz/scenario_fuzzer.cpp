// Fuzzes the scenario reader (with its `faults:` key): bad input throws ConfigError, nothing else
// escapes or crashes, and an accepted scenario evaluates to finite values within its limits.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "rigmpc/model/hard_limits.hpp"
#include "rigmpc/model/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rigmpc;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const Scenario s = ParseScenario(YamlNode::LoadString(text, "fuzz.yaml"), "fuzz");
    const double ts = 0.005;
    const long ticks = s.Ticks(ts);
    if (ticks < 1) std::abort();
    double preview[20];
    // Sample the profiles at up to 2000 points over the run (and just past it).
    const long stride = std::max(1L, ticks / 2000);
    for (long k = 0; k <= ticks + 10; k += stride) {
      const double t = static_cast<double>(k) * ts;
      const double r = s.reference.Value(t);
      const double b = s.brake.Value(t);
      if (!std::isfinite(r) || std::abs(r) > kSpeedLimit + 1e-9) std::abort();
      if (!std::isfinite(b) || std::abs(b) > 5.0 + 1e-9) std::abort();
      s.Preview(t, ts, preview);
      for (double p : preview)
        if (!std::isfinite(p)) std::abort();
    }
    for (const Fault& f : s.faults) {
      if (!std::isfinite(f.t) || !std::isfinite(f.duration) || !std::isfinite(f.magnitude)) std::abort();
      (void)ToString(f.kind);
    }
  } catch (const ConfigError&) {
  }
  return 0;
}
