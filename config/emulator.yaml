# The rig emulator (model/emulator.hpp). Units: speed and effort in tachometer volts, commands in
# volts, times in seconds. Effort = the steady speed a drive would hold against viscous loss alone.
#
# Calibrated (tests/identify/calibrate_emulator_test.cpp, docs/identify.md) so that the report's
# identification experiments run on the emulator return the report's table: G1+, G1-, G2+, G2- within
# 2.2 % (A0, tau) and 0.002 V (operating speed), the validation (section 1.4) A0 = 28.9 with tau =
# 1.914 s; motor 1 alone saturates at +-6.56 V, both motors at 6.66 V; both motors at 2.5 V take the
# shaft from -6 V to +6 V in 0.34 s, motor 1 alone in 0.70 s. The MPC meets its requirements on it
# because its feedforward inverts the identified static characteristic (config/rig.yaml's
# plant.motors[i].static_characteristic, measured on this file by `rigmpc identify --experiment
# static --write`), not just the dead zone (docs/identify.md). The first calibration, without the
# command map (validation A0 25), is in git history (commit 4ae6a68, config/emulator.yaml).
emulator:
  seed: 1
  substeps: 10                       # integration steps per 5 ms tick
  shaft:                             # tau * w' = -w - drag w|w| + e1 + e2 - sign(w) (coulomb + brake)
    tau_positive: 1.9875             # [s], w >= 0; identified tau = tau / (1 + 2 drag |w| - d effort / dw)
    tau_negative: 1.9300             # [s], w < 0
    breakaway_command: 1.5           # stiction: motor-1 command that frees the shaft from rest [V]
    coulomb_effort: 0.3              # kinetic friction [effort V]: a coasting shaft comes to rest
    quadratic_drag: 0.00351          # windage [effort V / V^2]: bends the characteristic near saturation
  saturation:                        # each drive's voltage headroom against back-EMF: stiffness * (speed -+ w)
    speed: 6.7574                    # one drive alone saturates near 6.56 V, two near 6.66 V
    stiffness: 34.9522
    sharpness: 20.0                  # smooth minimum of demand and headroom; 20 is close to a hard limit
  drives:
    # Per drive and sign: gain at the reference speed (the report's operating speed), the dead band of
    # the command (sign of u), the relative gain rise per V of |w| above the reference speed (sign of w).
    # The command map (sign of u; a Hammerstein input nonlinearity of the drive): x = |u| - dead_zone
    # becomes x + boost x / (1 + (x / boost_knee)^boost_sharpness)^(1 / boost_sharpness), i.e. the
    # drive is (1 + boost) times steeper just past its dead band and back to its nominal gain above
    # boost_knee volts past it (a smooth knee). Motor 1's positive commands have it: 1.57 x steeper up
    # to 0.14 V past the dead band (about 1.2 V of command), so the static gain is about 29 V/V near
    # 1.15 - 1.2 V and about 21 V/V above (section 1.4's A0 = 30 and G1+'s 24.88 over 1.13 - 1.26 V),
    # with the pole unchanged (an input map does not feed back into the pole, as the report found).
    # boost 0 (or no boost keys) is a plain dead band.
    - {gain_positive: 20.885, gain_negative: 25.127, reference_speed_positive: 2.15, reference_speed_negative: -1.494,
       dead_zone_positive: 1.0551, dead_zone_negative: 1.0303, gain_rise_positive: -0.0044, gain_rise_negative: -0.0055,
       boost_positive: 0.5682, boost_negative: 0.0211, boost_knee: 0.1407, boost_sharpness: 10.973}
    - {gain_positive: 23.465, gain_negative: 24.906, reference_speed_positive: 2.4, reference_speed_negative: -2.51,
       dead_zone_positive: 0.9844, dead_zone_negative: 0.9872, gain_rise_positive: -0.0325, gain_rise_negative: 0.0196,
       boost_positive: 0.0, boost_negative: 0.0032, boost_knee: 0.1491, boost_sharpness: 4.0}
  tachometer:
    noise_std: 0.01                  # [V]
    quantum: 0.001                   # [V]: the CAN frame carries mV
  position:
    counts_per_volt_second: 200.0    # raw counts per (speed V x s); int16, wrapping
    noise_counts: 0.5
  command_delay_ticks: 0             # transport delay of the commands [ticks]
  heartbeat_timeout: 0.3             # the rig zeroes the motors after 300 ms without the controller
