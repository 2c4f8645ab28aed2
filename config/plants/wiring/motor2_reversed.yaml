# A wiring fault for bring-up tests (rigmpc emulate --wiring FILE; `rigmpc check` must fail on it):
# motor 2's leads swapped.
wiring:
  motor2: reversed
