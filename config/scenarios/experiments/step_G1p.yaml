description: "Open loop: the report's G1+ step experiment (section 1.3): saturate, hold the operating point, a 0.13 V step"
# An open-loop scenario: the motors get u1 and u2 as written, no controller closes the loop; the
# supervisor still stops on overspeed, lost samples and device faults. Run it and fit the log:
#   rigmpc run --scenario experiments/step_G1p --log out/g1p.csv && rigmpc identify --log out/g1p.csv
# or in one go: rigmpc identify --plant PLANT --scenario config/scenarios/experiments/step_G1p.yaml
duration: 29.0
open_loop:
  u1:
    - {t: 0.0, hold: 2.0}      # breaks the stiction, saturates the speed
    - {t: 3.0, hold: 1.13}     # the operating point OP1+
    - {t: 15.0, hold: 1.26}    # the step
  u2:
    - {t: 0.0, hold: 0.0}
