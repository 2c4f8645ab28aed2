description: "R1: from -6 V to +6 V, the hardest step; needs both motors"
duration: 3.0
reference:
  - {t: 0.0, hold: -6.0}
  - {t: 1.5, hold: 6.0}
