description: "half the samples are the previous tick's again (duplicated frames) for 1 s, across the step: ride through"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 3.0, hold: 5.0}
brake:
  - {t: 0.0, hold: 0.0}
faults:
  - {t: 2.5, duration: 1.0, kind: duplicated}
