# The plant family of `rigmpc robustness` (model/plant_family.hpp): rigs that differ from the
# calibrated emulator in numbers and in structure, for closed-loop claims that do not rest on one
# emulator. Every knob is a scale of the base emulator's value unless said otherwise; the command
# delay is ticks added to the base's.
family:
  description: "gains and time constants +-20 %, friction per drive, on the shaft or both, dead zones and stiction +-30 %, an unstated delay of 0 or 1 tick, tachometer noise x0.5-2"
  base: ../emulator.yaml
  seed: 2026
  samples: 50
  sample:
    drive_gain: [0.8, 1.2]                         # each drive, each direction, drawn apart
    tau: [0.8, 1.2]                                # the shaft's time constant, each direction
    friction: [0.7, 1.3]                           # dead bands and Coulomb friction
    friction_on_shaft: {choices: [0.0, 0.5, 1.0]}  # per drive, both, once on the shaft
    stiction: [0.7, 1.3]                           # the breakaway's excess over the dead zone
    command_delay_ticks: {choices: [0, 1]}         # added to the base's; not stated in the rig config
    noise: [0.5, 2.0]
    brake: [0.9, 1.1]
  corners:
    - name: calibrated
      description: "the calibrated emulator itself (config/emulator.yaml)"
      set: {}
    - name: shaft_friction_strong
      description: "drives 7 % stronger, friction once on the shaft (breakaway 1.4 V of motor 1), back-EMF fading above about 5.6 V"
      set: {drive_gain: 1.07, friction_on_shaft: 1.0, stiction: 0.79, back_emf_sharpness: 6.0}
    - name: weak_slow_delayed
      description: "drives 12 % weaker and 12 % slower, 20 % more friction, one tick of command delay, twice the tachometer noise"
      set: {drive_gain: 0.88, tau: 1.12, friction: 1.2, command_delay_ticks: 1, noise: 2.0}
    - name: strong_fast
      description: "drives 20 % stronger, shaft 20 % faster, 20 % less friction"
      set: {drive_gain: 1.2, tau: 0.8, friction: 0.8}
    - name: high_stiction
      description: "30 % more friction, half of it on the shaft, 60 % more stiction"
      set: {friction: 1.3, friction_on_shaft: 0.5, stiction: 1.6}
    - name: eddy_brake
      description: "an eddy-current brake (torque in proportion to speed, none at rest), friction on the shaft"
      set: {brake_viscous: 1, friction_on_shaft: 1.0}
