# rigmpc configuration of the "DC motor and brake" rig. Speeds and commands in volts.
# Every key is required unless its reader says otherwise; unknown keys are errors.

plant:
  ts: 0.005                 # sample time [s]
  speed_limit: 6.5          # feasible |speed| [V] (report, figure 1.1)
  command_delay_ticks: 0    # known transport delay of the commands [ticks]; the estimator and MPC predict through it
  friction: per_drive       # per_drive (a dead band per drive's command) or shaft (one Coulomb friction against the motion)
  motors:
    # The report's identified models G(s) = A0 / (tau s + 1) around operating points (section 1).
    - command_limits: [-2.5, 2.5]
      dead_zone: 1.04       # Coulomb friction seen from motor 1's command [V]
      positive: {A0: 24.88, tau: 1.915, op_command: 1.13, op_speed: 2.15}    # G1+
      negative: {A0: 24.31, tau: 1.85, op_command: -1.1, op_speed: -1.494}   # G1-
      # Optional: the static characteristic (figure 1.1), steady speed from motion [command V, speed V],
      # per direction, unsaturated points (`rigmpc identify --experiment static --write`, here on
      # config/emulator.yaml). With it the friction model inverts the measured characteristic (speed / A0),
      # not just the dead zone (model/friction.hpp, docs/identify.md); without it, the dead zone.
      static_characteristic:
        positive: [[1.100, 1.187], [1.150, 2.782], [1.200, 4.217], [1.250, 5.263]]
        negative: [[-1.050, -0.226], [-1.100, -1.492], [-1.150, -2.732], [-1.200, -3.931], [-1.250, -5.096]]
    - command_limits: [-2.5, 2.5]
      dead_zone: 1.0
      positive: {A0: 19.51, tau: 1.7, op_command: 1.1, op_speed: 2.4}       # G2+
      negative: {A0: 26.86, tau: 2.09, op_command: -1.1, op_speed: -2.51}   # G2-
      static_characteristic:
        positive: [[1.050, 1.301], [1.100, 2.398], [1.150, 3.420], [1.200, 4.370], [1.250, 5.258]]
        negative: [[-1.050, -1.240], [-1.100, -2.508], [-1.150, -3.828], [-1.200, -5.201]]

estimator:                  # Kalman filter of speed and brake disturbance d (estimator/, docs/estimator.md)
  # Every key is optional (defaults in estimator/include/rigmpc/estimator/speed_estimator.hpp).
  # d is in motor-1 command volts; a brake of b V reads as d ~ -1.06 b while moving forward.
  measurement_std: 0.0100   # tachometer: sqrt(0.01^2 + 0.001^2/12), config/emulator.yaml's noise + 1 mV rounding [V]
  speed_process_std: 0.0005 # model error per tick [V]
  disturbance_process_std: 0.005  # random-walk step of d per tick [command V]: raise for a faster d, costs speed noise
  disturbance_trend_gain: 0.01  # share of d's corrections its trend learns at a held speed: a ramped brake followed with less lag; 0 = off
  outlier_sigmas: 30.0      # innovation gate [std]: passes brake steps up to ~1.7 V, rejects a 2 V spike
  fault_after_rejections: 20  # consecutive rejected or missing samples that make a sensor fault
  reacquire_after: 3        # consecutive same-sign out-of-gate samples are a real transient, not a spike
  friction_smoothing: 0.05  # the friction model's smoothing [V] (the estimator uses the exact map)
  gain: steady_state        # steady_state (DARE) or time_varying (Riccati recursion from the initial covariance)
  initial_speed_std: 0.0100 # time-varying start [V]
  initial_disturbance_std: 1.0    # time-varying start [command V]
  region_blend: 0.05        # |speed| band [V] over which the +/- models and gains are blended (no jump)
  input_uncertainty_std: 0.5  # [V] of effective command while a drive is at its limit, both push, one brakes a changing speed, or after a command step that the delay makes this uncertain (a step of 2x this until the delay is learnt): d learns little then
  friction_structure_std: 0.5 # std of the learnt shaft fraction of the friction at start (from plant.friction); 0 = fixed
  friction_structure_process_std: 0.002  # its random-walk step per tick
  learn_friction_size: true # friction size: smaller from a d aiding the motion (to 25 %), wider from weak braking (150 %;
                            # needs friction_structure_std and command_delay_std above 0)
  friction_size_std: 0.2    # the size's std at start (of the config's) for the first pushes of a run to learn a smaller one at once; 0 = not (docs/estimator.md)
  late_change_update: true  # until the delay is learnt, a command change's effect half a tick off goes into
                            # the speed, not d (docs/estimator.md)
  change_threshold: 20.0    # step detector: likelihood ratio of a step of d (brake) that moves the estimate at once; 0 = off
  change_covariance: true   # a detected step's size uncertainty joins the covariance: the filter learns what it missed at once
  change_window: 10         # ticks back the step's onset is looked for (at most 16)
  command_delay_std: 0.5    # std of the learnt error of plant.command_delay_ticks at start [ticks]; 0 = none learnt
  command_delay_process_std: 0.002  # its random-walk step per tick [ticks]
  position:                 # fusion of the two position sensors (raw int16 counts, unwrapped)
    enabled: false          # measured: no gain in speed noise or d speed on the emulator (docs/estimator.md)
    counts_per_volt_second: 200.0
    signs: [1, -1]          # pos2 is mounted reversed
    noise_counts: 0.577     # sqrt(0.5^2 + 1/12): noise + 1-count rounding

supervisor:                 # safety supervisor (control/supervisor.hpp)
  bridge_ticks: 5           # missing or invalid samples bridged by the estimator, then a safe stop
  overspeed: 7.5            # |speed| at or above this stops the run [V]; at most max_sample_speed
  max_sample_speed: 10.0    # samples beyond this are invalid [V]; at most the tachometer's 10 V
  ramp_rate: 50.0           # command ramp to zero in a safe stop [V/s]; at least 2.5 V / max_stop_time
  max_stop_time: 1.0        # a safe stop ends within this [s] (at most 1 s); a signal during a stop ends it at once
  overspeed_ticks: 3        # fresh samples beyond overspeed in a row before the stop (one spike is not an overspeed)
  tracking_error_limit: 3.0 # |r - y_hat| [V] that, held for tracking_error_time, stops the run (stall, dead drive); 0 = off
  tracking_error_time: 1.5  # [s]; a full -6 -> 6 V reversal is off by more than 3 V for about 0.2 s
  stall_command: 2.25       # either motor at or above this [V] ...
  stall_speed: 0.2          # ... while |y_hat| is at most this [V] ...
  stall_time: 1.5           # ... for this long [s] stops the run: a held shaft at any reference; 0 = off

mpc:                        # the condensed MPC (mpc/condensed_mpc.hpp)
  horizon: 20               # N [ticks] = 0.1 s of preview
  formulation: condensed    # condensed (the inputs only, dense H) or sparse (states too, banded: long horizons)
  backend: dense            # the QP solver: dense (real-time active set), sparse (interior point, SuiteSparse LDL), ipopt (reference); the sparse formulation takes only the sparse backend
  tracking_weight: 1.0      # q on (y - r)^2
  input_weights: [0.002, 0.04]   # R on (u - u_s)^2: the report's 1 : 20 ratio
  move_weights: [0.001, 0.001]   # S on the change of u per tick (smoothness, R2)
  motor2_penalty: quadratic # quadratic, or l1 (motor 2 exactly zero unless needed)
  l1_weight: 0.05           # linear weight on |u2| with l1
  rate_limit: 0.0           # |du/dt| per motor [V/s]; 0 = none
  soft_speed_limit: false   # |y| <= speed_limit + slack, exact penalty
  soft_limit_penalty: 100.0 # weight on the slack
  terminal_cost: true       # Riccati terminal weight at stage N
  friction_feedforward: true  # the drives' static input map inverted outside the QP (plant.motors[i]: dead zone or static_characteristic)
  friction_smoothing: 0.05  # [V] of effective command over which the inverse is smoothed
  friction_uncertainty: 0.0 # > 0: motor 1's inverse keeps its side until v1 is this fraction of the dead zone past zero
  friction_standstill_band: 0.05 # [V]: the inverse fades out while max |r| of the preview and |y_hat| are inside it
  motor2_threshold: 0.1     # motor 2's effective commands below this are not sent (R5) [V]
  delay_hedge_margin: 0.01  # [V]: while a tick more delay is plausible, a plant that slow lands within this of r; 0 = off
  landing_time_constant: 0.0  # [s]: reference steps tracked as a first-order approach (0.014 with a stated delay: docs/mpc.md); 0 = off
  region_hysteresis: 0.05   # speed band [V] around 0 before the +/- models switch
  max_iterations: 0         # QP iteration cap; 0 = from the solver's time budget

pi:                         # the report's PI (section 2; control/pi.hpp, docs/baselines.md)
  gain_margin_db: 6.0       # kp from this gain margin of the DISCRETE loop (ZOH plant, Tustin PI)
  report_kp: 24.0           # the report's kp: the "pi_report" tuning (2.1 dB margin on the discrete loop)
  sharing: overflow         # motor1 (u2 = 0) | split (u2 = motor2_fraction of v) | overflow (motor 2 adds what motor 1 cannot)
  motor2_fraction: 0.5      # split only
  tracking_ratio: 1.0       # anti-windup back-calculation time constant Tt = tracking_ratio * Ti (control/pi.hpp)

lqr:                        # the report's state feedback (section 3.4; control/lqr.hpp)
  Q: 1.0
  R: [1.0, 5.0]             # diagonal: motor 2 five times dearer

lqi:                        # the report's final LQI (section 3.4, figure 3.5; control/lqi.hpp)
  Q: [1.0, 1.0]             # diagonal on [speed, Ki * integrator]
  R: [1.0, 20.0]
  Ki: 500.0                 # the multiplier on the Tustin integrator's output
  tracking_time: 0.005      # anti-windup back-calculation time constant [s]

io:                         # device IO (io/io_config.hpp, docs/io.md): CANopen-style frame map and timing
  rig_node: 0x10            # CANopen node ids
  controller_node: 0x01
  reply_timeout: 0.003      # realtime clock: wait this long for TPDO1 after SYNC [s]
  lockstep_reply_timeout: 0.02  # lockstep/fast clocks [s]
  heartbeat_period: 0.1     # own heartbeat [s]
  heartbeat_timeout: 0.3    # the rig's heartbeat missing this long is a fault [s]
  rig_state_persistence: 0.2  # the rig's heartbeat saying non-operational this long is a fault [s]; one such frame is counted
  start_timeout: 1.0        # NMT start until the rig's heartbeat says operational [s]
  bus_off_timeout: 0.1      # a bus-off not restarted within this is a fault [s]
  udp: {controller: "127.0.0.1:15701", rig: "127.0.0.1:15710"}   # defaults of --plant udp
  frames:                   # every COB-ID, length, offset, type, scale (physical = raw * scale) and valid range
    sync: {id: 0x080, len: 1, fields: {counter: {offset: 0, type: uint8, range: [1, 240]}}}
    sensors:                # TPDO1, the rig's answer to each SYNC
      id: 0x190
      len: 8
      fields:
        speed: {offset: 0, type: int16, scale: 0.001, range: [-12.0, 12.0]}   # [V], mV on the wire
        pos1: {offset: 2, type: int16}
        pos2: {offset: 4, type: int16}
        status: {offset: 6, type: uint8}
        sync: {offset: 7, type: uint8, range: [1, 240]}
    commands:               # RPDO1, the controller's command after each SYNC
      id: 0x210
      len: 8
      enable_bit: 0         # bit of flags
      fields:
        u1: {offset: 0, type: int16, scale: 0.001, range: [-2.5, 2.5]}     # the drive rating: no map may exceed it
        u2: {offset: 2, type: int16, scale: 0.001, range: [-2.5, 2.5]}
        brake: {offset: 4, type: int16, scale: 0.001, range: [-10.0, 10.0]}
        flags: {offset: 6, type: uint8}
        sync: {offset: 7, type: uint8, range: [1, 240]}
    heartbeat: {base: 0x700}  # COB-ID = base + node id: 0x701 controller, 0x710 rig
    nmt: {id: 0x000}
    emcy: {id: 0x090, len: 8}

logger:                     # the run log writer (io/run_log.hpp)
  ring_capacity: 16384      # records between the tick and the writer thread (~80 s of ticks); a full ring drops
  drain_period: 0.02        # the writer thread wakes this often [s]
