name: lab1_hold_voltage
description: >
  The hold voltage V_hold = R·(K_a/K_t)·(J^{-T}G)_i = 0.1233 V (print it with
  `stewart-run inspect --pose 0,0,0.25,0,0,0`): the motors carry the weight and the platform
  stays within 0.1 mm of home for 2 s.
duration_s: 2.0
model:
  integrator: rk4
controller:
  kind: open_loop
  period_s: 0.001
  source: constant
  voltage_v: 0.1233
bounds:
  - final: {signal: pose.z, value: 0.25, tolerance: 0.0001}
  - max_abs: {signal: pose_rate.z, value: 0.0001}
