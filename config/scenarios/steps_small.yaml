description: "R1, R2: small steps (2 -> 2.5 -> 2, -2 -> -2.5) and steps to and from 0"
duration: 9.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.5, hold: 2.0}
  - {t: 2.0, hold: 2.5}
  - {t: 3.0, hold: 2.0}
  - {t: 4.0, hold: 0.0}
  - {t: 5.0, hold: -2.0}
  - {t: 6.5, hold: -2.5}
  - {t: 7.5, hold: 0.0}
