description: "the shaft blocked (a 10 V brake, twice what both motors hold) at 5 V: a tracking-error stop, not a 3 s stall at full current"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 1.0, hold: 5.0}
brake:
  - {t: 0.0, hold: 0.0}
faults:
  - {t: 2.0, duration: 3.0, kind: brake_overload, magnitude: 10.0}
