name: fail_tight_settling
description: >
  Meant to fail: the heave step of pid_step_heave with a settling-time bound (20 ms) far tighter
  than the plant's mechanics allow. Demonstrates an expected failure.
expect: fail
duration_s: 0.5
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
  - settling_time: {signal: pose.z, max_s: 0.02, band_percent: 2, start_s: 0.1}
