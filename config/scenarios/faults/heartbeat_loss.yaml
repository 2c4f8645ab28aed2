description: "the rig's heartbeat stops at 2 s (samples still come): safe stop after heartbeat_timeout 0.3 s, rig fault"
duration: 5.0
reference:
  - {t: 0.0, hold: 0.0}
  - {t: 0.2, hold: 3.0}
  - {t: 3.0, hold: 5.0}
brake:
  - {t: 0.0, hold: 0.0}
faults:
  - {t: 2.0, kind: heartbeat_loss, magnitude: 0.3}
