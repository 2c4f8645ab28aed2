description: "60 s of steps, brakes and a 4 Hz sine: the realtime lateness measurement (README)"
duration: 60.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 1.0, hold: 3.0}
  - {t: 10.0, hold: 6.0}
  - {t: 20.0, hold: -6.0}
  - {t: 30.0, sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}
  - {t: 40.0, hold: 2.0}
  - {t: 50.0, hold: -3.0}
brake:
  - {t: 0.0, hold: 0.0}
  - {t: 5.0, hold: 0.5}
  - {t: 7.0, hold: 0.0}
  - {t: 45.0, hold: 0.5}
  - {t: 47.0, hold: 0.0}
