# The calibrated emulator with one tick of command delay that the rig config does not state, and
# the tachometer's noise drawn as config/plants/family.yaml draws it (x0.5-2): what an unknown tick
# costs a plant the model otherwise knows exactly
# (`rigmpc robustness --family config/plants/unstated_tick.yaml`; docs/plant_family.md).
family:
  description: "the calibrated emulator, one unstated tick of command delay, tachometer noise x0.5-2"
  base: ../emulator.yaml
  seed: 2026
  samples: 50
  sample:
    command_delay_ticks: {choices: [1]}
    noise: [0.5, 2.0]
