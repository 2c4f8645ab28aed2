# A rig that is not the report's: config/emulator.yaml with the drives' gains 10 % apart (motor 1
# stronger, motor 2 weaker), the shaft's time constants 10 % apart (faster forward, slower backward),
# other dead zones (motor 1 +0.03 V, motor 2 -0.03 V), 20 % more Coulomb friction and another seed.
# The commissioning chain runs on it end to end (tests/commissioning): `rigmpc emulate --config
# config/plants/perturbed.yaml` as the rig, then check, identify over UDP, and the MPC with the written
# config (docs/commissioning.md).
emulator:
  seed: 7
  substeps: 10
  shaft:
    tau_positive: 1.7888             # 0.9 x 1.9875
    tau_negative: 2.1230             # 1.1 x 1.9300
    breakaway_command: 1.5
    coulomb_effort: 0.36             # 1.2 x 0.3
    quadratic_drag: 0.00351
  saturation:
    speed: 6.7574
    stiffness: 34.9522
    sharpness: 20.0
  drives:
    # motor 1: gains 1.1 x, dead zones + 0.03 V; motor 2: gains 0.9 x, dead zones - 0.03 V
    - {gain_positive: 22.974, gain_negative: 27.640, reference_speed_positive: 2.15, reference_speed_negative: -1.494,
       dead_zone_positive: 1.0851, dead_zone_negative: 1.0603, gain_rise_positive: -0.0044, gain_rise_negative: -0.0055,
       boost_positive: 0.5682, boost_negative: 0.0211, boost_knee: 0.1407, boost_sharpness: 10.973}
    - {gain_positive: 21.119, gain_negative: 22.415, reference_speed_positive: 2.4, reference_speed_negative: -2.51,
       dead_zone_positive: 0.9544, dead_zone_negative: 0.9572, gain_rise_positive: -0.0325, gain_rise_negative: 0.0196,
       boost_positive: 0.0, boost_negative: 0.0032, boost_knee: 0.1491, boost_sharpness: 4.0}
  tachometer:
    noise_std: 0.01
    quantum: 0.001
  position:
    counts_per_volt_second: 200.0
    noise_counts: 0.5
  command_delay_ticks: 0
  heartbeat_timeout: 0.3
