description: "R1 from rest: the shaft sticks at 0 V until ~1.5 V of command breaks it away"
duration: 9.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 1.0}
  - {t: 1.5, hold: 0.0}
  - {t: 3.0, hold: -4.0}
  - {t: 4.5, hold: 0.0}
  - {t: 6.0, hold: 4.0}
  - {t: 7.5, hold: 0.0}
