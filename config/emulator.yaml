# The rig emulator (model/emulator.hpp). Units: speed and effort in tachometer volts, commands in
# volts, times in seconds. Effort = the steady speed a drive would hold against viscous loss alone.
emulator:
  seed: 1
  substeps: 10                       # integration steps per 5 ms tick
  shaft:
    tau_positive: 1.81               # mean of the report's tau1+ and tau2+ (one shaft, one pole)
    tau_negative: 1.97               # mean of tau1- and tau2-
    gain_rise_per_volt: 0.078        # gain +7.8 %/V of |speed|: A0 ~25 at OP1+, ~30 near 4.8 V (1.2 V command)
    breakaway_command: 1.5           # stiction: motor-1 command that frees the shaft from rest [V]
  saturation:                        # each drive's headroom against back-EMF: stiffness * (speed - w)
    speed: 6.85                      # one drive alone saturates near 6.5 V, two near 6.7 V
    stiffness: 20.0
  drives:
    # Gains and dead zones from the report's operating points: dead zone = |op_command| - |op_speed| / A0.
    - {gain_positive: 24.88, gain_negative: 24.31, reference_speed_positive: 2.15, reference_speed_negative: -1.494,
       dead_zone_positive: 1.0436, dead_zone_negative: 1.0385}
    - {gain_positive: 19.51, gain_negative: 26.86, reference_speed_positive: 2.4, reference_speed_negative: -2.51,
       dead_zone_positive: 0.977, dead_zone_negative: 1.0066}
  tachometer:
    noise_std: 0.01                  # [V]
    quantum: 0.001                   # [V]: the CAN frame carries mV
  position:
    counts_per_volt_second: 200.0    # raw counts per (speed V x s); int16, wrapping
    noise_counts: 0.5
  command_delay_ticks: 0             # transport delay of the commands [ticks]
  heartbeat_timeout: 0.3             # the rig zeroes the motors after 300 ms without the controller
