name: pid_step_roll
description: >
  Per-leg PID (eq. 21) at 1 kHz: a 0.05 rad (2.9°) roll step at t = 0.1 s; the other axes must
  stay put.
duration_s: 1.0
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 200000
  kd: 40
  anti_windup: clamp
reference:
  add:
    - step: {axis: roll, amplitude: 0.05, at_s: 0.1}
bounds:
  - final: {signal: pose.roll, value: 0.05, tolerance: 0.0005}
  - overshoot: {signal: pose.roll, max_percent: 10, start_s: 0.1}
  - settling_time: {signal: pose.roll, max_s: 0.5, band_percent: 2, start_s: 0.1}
  - max_abs: {signal: error.z, value: 0.002}
  - leg_stroke: {}
  - voltage_saturation: {}
