name: lab4_step_100hz_retuned
expect: pass
description: >
  Retuned for 100 Hz with one period of delay in mind: g = 0.26 (a
  quarter of the loop gain that one period of delay tolerates); ki and kd scaled with kp.
duration_s: 1.0
controller:
  kind: pid
  period_s: 0.01
  kp: 8000
  ki: 80000
  kd: 16
  anti_windup: clamp
reference:
  add:
    - step: {axis: z, amplitude: 0.01, at_s: 0.1}
bounds:
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
