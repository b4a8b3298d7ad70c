name: lab2_good_tuning
expect: pass
description: >
  Per-leg PID on leg length (eq. 21) at 1 kHz, kp = 20000 V/m, ki = 200000 V/(m·s),
  kd = 40 V·s/m: a 10 mm heave step at t = 0.1 s settles within 2 % in under 0.5 s with
  less than 10 % overshoot.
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
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
  - voltage_saturation: {}
