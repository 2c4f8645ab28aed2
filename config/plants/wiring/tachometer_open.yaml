# A wiring fault for bring-up tests (rigmpc emulate --wiring FILE; `rigmpc check` must fail on it):
# the tachometer not connected: it reads 0 V.
wiring:
  tachometer: open
