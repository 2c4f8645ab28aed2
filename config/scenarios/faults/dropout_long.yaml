description: "sensor dropout for 20 ticks (beyond bridge_ticks): safe stop, measurement lost"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 3.0, hold: 5.0}
brake:
  - {t: 0.0, hold: 0.0}
faults:
  - {t: 2.0, duration: 0.1, kind: dropout}
