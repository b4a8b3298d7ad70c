name: laws_heave_step_pid
description: >
  Law comparison: a 10 mm heave step at t = 0.1 s (large enough to saturate the 12 V supply, so every law slews alike); the paper's per-leg PID (eq. 21) with the suite's gains.
compare: heave_step   # one table per task in the report's law comparison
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
    - step: {axis: z, amplitude: 0.01, at_s: 0.1}
bounds:
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
  - overshoot: {signal: pose.z, max_percent: 5, start_s: 0.1}
  - rise_time: {signal: pose.z, max_s: 0.15, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.2, band_percent: 2, start_s: 0.1}
  - max_abs: {signal: leg_error.*, value: 0.00002, from_s: 0.5}
  - leg_stroke: {}
