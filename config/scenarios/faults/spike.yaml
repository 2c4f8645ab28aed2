description: "2 V spikes (one tick each) and a -3 V spike: rejected by the innovation gate, ride through"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 3.0, hold: 5.0}
brake:
  - {t: 0.0, hold: 0.0}
faults:
  - {t: 1.5, duration: 0.005, kind: spike, magnitude: 2.0}
  - {t: 2.0, duration: 0.005, kind: spike, magnitude: 2.0}
  - {t: 2.5, duration: 0.005, kind: spike, magnitude: -3.0}
  - {t: 3.5, duration: 0.005, kind: spike, magnitude: 2.0}
