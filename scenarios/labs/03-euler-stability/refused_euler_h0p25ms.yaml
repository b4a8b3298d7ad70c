name: lab3_refused_euler_h0p25ms
description: >
  Refused by design (exit 2, nothing runs): forward Euler on the motor current (eq. 18)
  multiplies the current error by 1 − hR/L each step; at h = 0.25 ms that is −1.29, so the
  current would grow without bound. `stewart-run` checks h < 2L/R = 0.218 ms before running.
duration_s: 1.0
model:
  integrator: euler
  plant_step_s: 0.00025
controller:
  kind: open_loop
  period_s: 0.001
  source: constant
  voltage_v: 1.0
bounds:
  - min: {signal: pose_rate.z, value: 0.0053, from_s: 0.2}
  - max: {signal: pose_rate.z, value: 0.0055, from_s: 0.2}
  - final: {signal: pose.z, value: 0.25525, tolerance: 0.0002}
  - max_abs: {signal: current.*, value: 0.42}
