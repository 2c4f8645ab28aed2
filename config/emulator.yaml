# The rig emulator (model/emulator.hpp). Units: speed and effort in tachometer volts, commands in
# volts, times in seconds. Effort = the steady speed a drive would hold against viscous loss alone.
#
# Calibrated (tests/identify/calibrate_emulator_test.cpp, docs/identify.md) so that the report's
# identification experiments run on the emulator return the report's table: G1+, G1-, G2+, G2- within
# 5 % (A0, tau) and 0.01 V (operating speed); motor 1 alone saturates at +-6.54 V, both motors at
# 6.69 V; both motors at 2.5 V take the shaft from -6 V to +6 V in 0.32 s, motor 1 alone in 0.62 s.
# The validation's gain near 1.2 V comes out at 25 here (the report: 30). config/emulator_validation.yaml
# adds motor 1's command map and gets 28.9; with it the MPC, whose feedforward inverts only the dead
# zone, overshoots 0.5 V steps by about 6 % of true speed, so it is not the default (docs/identify.md).
emulator:
  seed: 1
  substeps: 10                       # integration steps per 5 ms tick
  shaft:                             # tau * w' = -w - drag w|w| + e1 + e2 - sign(w) (coulomb + brake)
    tau_positive: 1.6394             # [s], w >= 0; the identified taus are larger: the gain rise feeds back
    tau_negative: 1.9311             # [s], w < 0
    breakaway_command: 1.5           # stiction: motor-1 command that frees the shaft from rest [V]
    coulomb_effort: 0.3              # kinetic friction [effort V]: a coasting shaft comes to rest
    quadratic_drag: 0.02394          # windage [effort V / V^2]: bends the characteristic near saturation
  saturation:                        # each drive's voltage headroom against back-EMF: stiffness * (speed -+ w)
    speed: 6.8531                    # one drive alone saturates near 6.54 V, two near 6.69 V
    stiffness: 25.0
    sharpness: 20.0                  # smooth minimum of demand and headroom; 20 is close to a hard limit
  drives:
    # Per drive and sign: gain at the reference speed (the report's operating speed), the dead band of
    # the command (sign of u), the relative gain rise per V of |w| above the reference speed (sign of w).
    - {gain_positive: 21.320, gain_negative: 25.006, reference_speed_positive: 2.15, reference_speed_negative: -1.494,
       dead_zone_positive: 1.0099, dead_zone_negative: 1.0266, gain_rise_positive: 0.0686, gain_rise_negative: 0.0243}
    - {gain_positive: 18.737, gain_negative: 24.266, reference_speed_positive: 2.4, reference_speed_negative: -2.51,
       dead_zone_positive: 0.9487, dead_zone_negative: 0.9784, gain_rise_positive: 0.0444, gain_rise_negative: 0.0526}
  tachometer:
    noise_std: 0.01                  # [V]
    quantum: 0.001                   # [V]: the CAN frame carries mV
  position:
    counts_per_volt_second: 200.0    # raw counts per (speed V x s); int16, wrapping
    noise_counts: 0.5
  command_delay_ticks: 0             # transport delay of the commands [ticks]
  heartbeat_timeout: 0.3             # the rig zeroes the motors after 300 ms without the controller
