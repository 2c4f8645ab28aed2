#include "rigmpc/control/controller.hpp"

namespace rigmpc {

const char* ToString(ControlStatus s) noexcept {
  switch (s) {
    case ControlStatus::kOk: return "ok";
    case ControlStatus::kIterationCap: return "iteration_cap";
    case ControlStatus::kFallback: return "fallback";
    case ControlStatus::kFault: return "fault";
  }
  return "?";
}

}  // namespace rigmpc
