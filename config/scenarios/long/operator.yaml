description: "10 minutes at 2 V, for an operator at the live console (rigmpc run --console): switch to manual, set, brake, stop"
duration: 600.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 1.0, hold: 2.0}
brake:
  - {t: 0.0, hold: 0.0}
