name: lab5_driver_limit_softer_pid
description: >
  Lab 5, driver part: the same 0.3 A driver limit with half the paper's kp and ki and kd 60:
  the loop asks for less current than the limit allows while braking, and the step
  overshoots about 7 % and settles in 0.27 s.
expect: pass
duration_s: 1.0
model:
  driver:
    current_limit_a: 0.3
    pwm_bits: 10
controller:
  kind: pid
  period_s: 0.001
  kp: 10000
  ki: 100000
  kd: 60
  anti_windup: clamp
reference:
  add:
    - step: {axis: z, amplitude: 0.01, at_s: 0.1}
bounds:
  - max_abs: {signal: current.*, value: 0.3000000001}
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
