description: "a 5 V brake for 1 s, beyond what both motors can hold: commands saturate, recover after release"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 3.0, hold: 5.0}
brake:
  - {t: 0.0, hold: 0.0}
faults:
  - {t: 1.5, duration: 1.0, kind: brake_overload, magnitude: 5.0}
