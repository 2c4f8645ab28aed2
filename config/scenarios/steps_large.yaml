description: "R1: full-range steps both ways from rest (0 -> 6 -> -6 -> 6 -> 0); -6 -> 6 needs both motors"
duration: 8.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.5, hold: 6.0}
  - {t: 2.5, hold: -6.0}
  - {t: 4.5, hold: 6.0}
  - {t: 6.5, hold: 0.0}
