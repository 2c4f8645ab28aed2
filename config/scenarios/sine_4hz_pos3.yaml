description: "R4: a 4 Hz sine of 1 V around 3.0 V, entered from a steady 3.0 V"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 1.5, sine: {offset: 3.0, amplitude: 1.0, freq_hz: 4.0}}
  - {t: 4.5, hold: 3.0}
