name: lab5_driver_limit_paper_pid
description: >
  Lab 5, driver part: the paper's PID without friction, through a driver that limits each
  leg's current to 0.3 A (10-bit PWM). The current sits at the limit while the step
  accelerates and again while it brakes, so the legs cannot stop in time: the step overshoots
  about 16 % and fails its 10 % bound.
expect: fail
duration_s: 1.0
model:
  driver:
    current_limit_a: 0.3
    pwm_bits: 10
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
  - max_abs: {signal: current.*, value: 0.3000000001}
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}   # fails: 15.9 %
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
