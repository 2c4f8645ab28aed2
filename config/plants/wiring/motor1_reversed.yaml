# A wiring fault for bring-up tests (rigmpc emulate --wiring FILE; `rigmpc check` must fail on it):
# motor 1's leads swapped: it turns the shaft against its command.
wiring:
  motor1: reversed
