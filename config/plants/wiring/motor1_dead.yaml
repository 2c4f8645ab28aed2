# A wiring fault for bring-up tests (rigmpc emulate --wiring FILE; `rigmpc check` must fail on it):
# motor 1's drive not connected: a dead motor.
wiring:
  motor1: open
