# The calibrated emulator with only the tachometer's noise drawn, as config/plants/family.yaml draws
# it (x0.5-2): what the noise alone costs a plant the model knows exactly
# (`rigmpc robustness --family config/plants/noise_only.yaml`; docs/plant_family.md).
family:
  description: "the calibrated emulator, tachometer noise x0.5-2"
  base: ../emulator.yaml
  seed: 2026
  samples: 50
  sample:
    noise: [0.5, 2.0]
