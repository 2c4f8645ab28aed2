description: "the plant gain 30 % below the model for the whole run: ride through, offset-free"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 3.0, hold: 5.0}
brake:
  - {t: 0.0, hold: 0.0}
faults:
  - {t: 0.0, kind: gain_error, magnitude: -0.3}
