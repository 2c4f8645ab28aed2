#include "rigmpc/model/fault_schedule.hpp"

#include <array>
#include <cmath>

namespace rigmpc {
namespace {

struct KindInfo {
  FaultKind kind;
  const char* name;
  double default_magnitude;
  double min;  // accepted magnitude range
  double max;
};

constexpr std::array<KindInfo, kFaultKinds> kKinds{{
    {FaultKind::kDropout, "dropout", 0.0, 0.0, 0.0},
    {FaultKind::kNaN, "nan", 0.0, 0.0, 0.0},
    {FaultKind::kStuck, "stuck", 0.0, 0.0, 0.0},
    {FaultKind::kSpike, "spike", 2.0, -20.0, 20.0},
    {FaultKind::kNoise, "noise", 0.1, 0.0, 5.0},
    {FaultKind::kLost, "lost", 0.5, 0.0, 1.0},
    {FaultKind::kDelayed, "delayed", 2.0, 1.0, 32.0},
    {FaultKind::kDuplicated, "duplicated", 0.5, 0.0, 1.0},
    {FaultKind::kNoReply, "no_reply", 0.0, 0.0, 0.0},
    {FaultKind::kHeartbeatLoss, "heartbeat_loss", 0.3, 0.0, 10.0},
    {FaultKind::kBusOff, "bus_off", 0.1, 0.0, 10.0},
    {FaultKind::kMotorDead, "motor_dead", 2.0, 1.0, 2.0},
    {FaultKind::kBrakeOverload, "brake_overload", 5.0, -10.0, 10.0},
    {FaultKind::kGainError, "gain_error", -0.3, -0.9, 2.0},
}};

const KindInfo& Info(FaultKind k) noexcept { return kKinds[static_cast<std::size_t>(k)]; }

}  // namespace

const char* ToString(FaultKind k) noexcept { return Info(k).name; }

std::optional<FaultKind> ParseFaultKind(const std::string& name) {
  for (const KindInfo& i : kKinds)
    if (name == i.name) return i.kind;
  return std::nullopt;
}

double DefaultMagnitude(FaultKind k) noexcept { return Info(k).default_magnitude; }

std::vector<Fault> ParseFaultSchedule(const YamlNode& list) {
  std::vector<Fault> faults;
  for (const YamlNode& item : list.Items()) {
    item.CheckKeys({"t", "duration", "kind", "magnitude"});
    Fault f;
    f.t = ReadInRange(item, "t", 0.0, 3600.0);
    f.duration = ReadInRange(item, "duration", 0.0, 3600.0, 0.0);
    const std::string name = item["kind"].AsString();
    const std::optional<FaultKind> kind = ParseFaultKind(name);
    if (!kind) {
      std::string known;
      for (const KindInfo& i : kKinds) known += std::string(known.empty() ? "" : ", ") + i.name;
      item["kind"].Fail("unknown fault kind '" + name + "' (known: " + known + ")");
    }
    f.kind = *kind;
    const KindInfo& info = Info(f.kind);
    f.magnitude = ReadInRange(item, "magnitude", info.min, info.max, info.default_magnitude);
    if (f.kind == FaultKind::kMotorDead && f.magnitude != 1.0 && f.magnitude != 2.0)
      item["magnitude"].Fail("motor_dead's magnitude is the motor: 1 or 2");
    if (f.kind == FaultKind::kDelayed && f.magnitude != std::round(f.magnitude))
      item["magnitude"].Fail("delayed's magnitude is a whole number of ticks");
    faults.push_back(f);
  }
  return faults;
}

}  // namespace rigmpc
