name: lab4_step_200hz
expect: pass
description: >
  The same gains at 200 Hz (a 115200-baud UART carries this rate): g = 0.22 with the lag of the legs (τ ≈ 4.5 ms).
duration_s: 1.0
controller:
  kind: pid
  period_s: 0.005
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
