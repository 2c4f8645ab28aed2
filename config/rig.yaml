# rigmpc configuration of the "DC motor and brake" rig. Speeds and commands in volts.
# Every key is required unless its reader says otherwise; unknown keys are errors.

plant:
  ts: 0.005                 # sample time [s]
  speed_limit: 6.5          # feasible |speed| [V] (report, figure 1.1)
  motors:
    # The report's identified models G(s) = A0 / (tau s + 1) around operating points (section 1).
    - command_limits: [-2.5, 2.5]
      dead_zone: 1.04       # Coulomb friction seen from motor 1's command [V]
      positive: {A0: 24.88, tau: 1.915, op_command: 1.13, op_speed: 2.15}    # G1+
      negative: {A0: 24.31, tau: 1.85, op_command: -1.1, op_speed: -1.494}   # G1-
    - command_limits: [-2.5, 2.5]
      dead_zone: 1.0
      positive: {A0: 19.51, tau: 1.7, op_command: 1.1, op_speed: 2.4}       # G2+
      negative: {A0: 26.86, tau: 2.09, op_command: -1.1, op_speed: -2.51}   # G2-

estimator:                  # Kalman filter of speed and brake disturbance (estimator/)
  measurement_std: 0.011    # tachometer noise incl. 1 mV quantization [V]
  speed_process_std: 0.004  # model error per tick [V]
  disturbance_process_std: 0.02   # random-walk step of d per tick [motor-1 command V]; raise for faster
  outlier_sigmas: 6.0       # innovations beyond this are rejected (spikes)
  fault_after_rejections: 20  # consecutive bad samples that make a sensor fault
  friction_smoothing: 0.1   # speed [V] over which the friction model's sign is smoothed

supervisor:                 # safety supervisor (control/supervisor.hpp)
  bridge_ticks: 5           # missing or invalid samples bridged by the estimator, then a safe stop
  overspeed: 7.5            # |speed| that stops the run [V]
  max_sample_speed: 10.0    # samples beyond this are invalid [V]
  ramp_rate: 50.0           # command ramp to zero in a safe stop [V/s]
