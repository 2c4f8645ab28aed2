description: "motor 1 stops responding at 1 s: motor 2 must take over"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 3.0, hold: 5.0}
brake:
  - {t: 0.0, hold: 0.0}
faults:
  - {t: 1.0, kind: motor_dead, magnitude: 1}
