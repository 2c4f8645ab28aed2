#pragma once
// Fault injection into any plant (docs/robustness.md): a Plant decorator that applies a fault
// schedule (model/fault_schedule.hpp, a scenario's `faults:` key) to the samples the inner plant
// returns and to the commands it receives. Sensor and link faults change the PlantSample (missing,
// NaN, stuck, spiked, noisy, lost, delayed, duplicated, no reply, bus-off) and fault() (heartbeat
// loss, bus-off); actuator faults change the command (a dead motor, a brake beyond what both motors
// can hold, a plant gain off the model). Tick k is at time k * ts.
//
// Real-time safe like the plants it wraps: Read and Write allocate nothing and never throw;
// fault() allocates only for its message once a link fault has been declared.

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "rigmpc/model/fault_schedule.hpp"
#include "rigmpc/model/plant.hpp"

namespace rigmpc {

struct FaultPlantOptions {
  double ts{0.005};
  std::uint64_t seed{1};
  /// Dead zones of the drives [V]: gain_error scales the command beyond them (the effort), so that
  /// -0.3 is the plant gain 30 % low rather than a wider dead zone.
  std::array<double, 2> dead_zone{1.04, 1.0};
};

class FaultPlant final : public Plant {
 public:
  static constexpr int kHistory = 64;  // ticks of samples kept for `delayed`

  /// Throws std::invalid_argument for ts <= 0 or a delay beyond kHistory - 1 ticks.
  FaultPlant(Plant& inner, std::vector<Fault> faults, const FaultPlantOptions& options = {});

  void Start() override { inner_.Start(); }
  PlantSample Read(long k) noexcept override;
  void Write(long k, const RigCommand& cmd) noexcept override;
  void Stop() noexcept override { inner_.Stop(); }
  std::string fault() const override;
  std::string name() const override { return inner_.name() + "+faults"; }

  /// Ticks each kind was active (on Read for sensor and link faults, on Write for actuator faults).
  long active_ticks(FaultKind k) const noexcept { return active_[static_cast<std::size_t>(k)]; }
  /// Samples this decorator changed, and commands it changed.
  long samples_altered() const noexcept { return samples_altered_; }
  long commands_altered() const noexcept { return commands_altered_; }
  /// The command last passed to the inner plant (after the actuator faults).
  const RigCommand& applied_command() const noexcept { return applied_; }
  const std::vector<Fault>& faults() const noexcept { return faults_; }
  Plant& inner() noexcept { return inner_; }

 private:
  Plant& inner_;
  std::vector<Fault> faults_;
  FaultPlantOptions opt_;
  std::vector<double> stuck_value_;            // per fault: the held speed (NaN before it starts)
  std::vector<double> link_since_;             // per fault: time the link fault began (NaN: never)
  std::string inner_name_;
  std::array<PlantSample, kHistory> history_{};  // the inner plant's samples by k % kHistory
  PlantSample last_returned_{};
  bool have_last_{false};
  double now_{};
  std::array<long, kFaultKinds> active_{};
  long samples_altered_{};
  long commands_altered_{};
  RigCommand applied_{0.0, 0.0, 0.0, false};
  char message_[160]{};
  bool declared_{false};
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

/// A FaultPlant that owns the plant it wraps (`rigmpc run` with a scenario that has faults).
class OwningFaultPlant final : public Plant {
 public:
  OwningFaultPlant(std::unique_ptr<Plant> inner, std::vector<Fault> faults, const FaultPlantOptions& options = {})
      : inner_(std::move(inner)), faults_(*inner_, std::move(faults), options) {}
  void Start() override { faults_.Start(); }
  PlantSample Read(long k) noexcept override { return faults_.Read(k); }
  void Write(long k, const RigCommand& cmd) noexcept override { faults_.Write(k, cmd); }
  void Stop() noexcept override { faults_.Stop(); }
  std::string fault() const override { return faults_.fault(); }
  std::string name() const override { return faults_.name(); }
  FaultPlant& faults() noexcept { return faults_; }

 private:
  std::unique_ptr<Plant> inner_;
  FaultPlant faults_;
};

}  // namespace rigmpc
