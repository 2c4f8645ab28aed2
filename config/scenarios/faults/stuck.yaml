description: "tachometer stuck from 2 s on, a step to 5 V at 3 s: must not drive the shaft blind"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 3.0, hold: 5.0}
brake:
  - {t: 0.0, hold: 0.0}
faults:
  - {t: 2.0, kind: stuck}
