#pragma once
// The in-process emulator behind the plant interface (the default plant). Read(k) samples the
// sensors at k Ts; Write(k, u) advances the emulator one Ts with u held.

#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/plant.hpp"

namespace rigmpc {

class EmulatorPlant final : public Plant {
 public:
  explicit EmulatorPlant(RigEmulator& emulator) : emu_(emulator) {}
  void Start() override {}
  PlantSample Read(long /*k*/) noexcept override {
    PlantSample s;
    s.m = emu_.Measure();
    s.status = SampleStatus::kFresh;
    return s;
  }
  void Write(long /*k*/, const RigCommand& cmd) noexcept override {
    last_ = cmd;
    emu_.Step(cmd);
  }
  void Stop() noexcept override { last_ = RigCommand{0, 0, 0, false}; }
  std::string name() const override { return "emulator"; }
  const RigCommand& last_command() const noexcept { return last_; }
  RigEmulator& emulator() noexcept { return emu_; }

 private:
  RigEmulator& emu_;
  RigCommand last_{};
};

}  // namespace rigmpc
