name: circle_xy
description: >
  Per-leg PID following a circle of 20 mm radius in the x–y plane at 0.5 Hz, at constant height.
duration_s: 4.0
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 200000
  kd: 40
  anti_windup: clamp
reference:
  add:
    - circle: {radius_m: 0.02, frequency_hz: 0.5}
bounds:
  - rms: {signal: error.x, max: 0.0005, from_s: 0.5}
  - rms: {signal: error.y, max: 0.0005, from_s: 0.5}
  - max_abs: {signal: error.z, value: 0.0005}
  - max_abs: {signal: leg_error.*, value: 0.002, from_s: 0.1}
  - leg_stroke: {}
