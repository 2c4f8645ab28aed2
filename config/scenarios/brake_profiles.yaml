description: "R3: brake ramps at 2 V, pulse trains (0.25 s on, 0.25 s off) at 4 V and -4 V"
duration: 11.5
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 2.0}
  - {t: 5.0, hold: 4.0}
  - {t: 8.0, hold: -4.0}
brake:
  - {t: 0.0, hold: 0.0}
  - {t: 1.5, ramp: {to: 1.0, rate: 1.0}}
  - {t: 3.0, ramp: {to: 0.0, rate: 1.0}}
  - {t: 6.0, hold: 0.4}
  - {t: 6.25, hold: 0.0}
  - {t: 6.5, hold: 0.4}
  - {t: 6.75, hold: 0.0}
  - {t: 7.0, hold: 0.4}
  - {t: 7.25, hold: 0.0}
  - {t: 9.0, hold: 0.4}
  - {t: 9.25, hold: 0.0}
  - {t: 9.5, hold: 0.4}
  - {t: 9.75, hold: 0.0}
  - {t: 10.0, hold: 0.4}
  - {t: 10.25, hold: 0.0}
