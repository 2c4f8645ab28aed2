description: "R3: brake steps on and off at 3 V, 5 V and -3 V"
duration: 12.5
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 4.0, hold: 5.0}
  - {t: 8.0, hold: -3.0}
brake:
  - {t: 0.0, hold: 0.0}
  - {t: 1.5, hold: 0.5}
  - {t: 3.0, hold: 0.0}
  - {t: 5.5, hold: 0.5}
  - {t: 7.0, hold: 0.0}
  - {t: 9.5, hold: 0.8}
  - {t: 11.0, hold: 0.0}
