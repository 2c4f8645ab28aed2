description: "The main job: start from rest, steps, a brake step, a full reversal, 4 Hz tracking"
duration: 10.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.5, hold: 3.0}
  - {t: 2.0, hold: 6.0}
  - {t: 4.0, hold: -6.0}
  - {t: 5.5, hold: 6.0}
  - {t: 7.0, sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}
  - {t: 9.5, hold: 0.0}
brake:
  - {t: 0.0, hold: 0.0}
  - {t: 1.2, hold: 0.5}
  - {t: 1.6, hold: 0.0}
