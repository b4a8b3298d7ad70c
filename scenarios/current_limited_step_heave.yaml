name: current_limited_step_heave
description: >
  pid_step_heave's PID and 10 mm heave step through a driver that limits each leg's current to
  0.5 A (a tenth of the stall current at the 24 V supply; PWM of 10 bits). The limit holds the
  current exactly at 0.5 A while the PID asks for more, so the step rises at the limited
  force; the integral winds up meanwhile, and the step overshoots (about 8 %, against 0.6 %
  unlimited) and settles about 0.12 s later than pid_step_heave.
duration_s: 1.0
model:
  driver:
    current_limit_a: 0.5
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
  - max_abs: {signal: current.*, value: 0.5000000001}               # never beyond the limit
  - min: {signal: driver_limiting.*, value: 1, from_s: 0.101, to_s: 0.106}  # limiting from the step
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}
  - rise_time: {signal: pose.z, max_s: 0.12, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.3, band_percent: 2, start_s: 0.1}
  - leg_stroke: {}
