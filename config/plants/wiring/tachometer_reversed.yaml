# A wiring fault for bring-up tests (rigmpc emulate --wiring FILE; `rigmpc check` must fail on it):
# the tachometer's leads swapped: it reads the speed with the wrong sign.
wiring:
  tachometer: reversed
