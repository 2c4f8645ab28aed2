description: "R4: a 4 Hz sine of 1 V around 0 V from rest: every half period crosses the stiction"
duration: 4.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.5, sine: {offset: 0.0, amplitude: 1.0, freq_hz: 4.0}}
  - {t: 3.5, hold: 0.0}
