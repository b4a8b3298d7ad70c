name: fig6_zero_voltage_discrete
description: >
  Paper Fig. 6: the paper's discrete-time model (forward Euler, eqs. 16–20, h = 0.1 ms, below
  the stability limit 2L/R = 0.218 ms) under 0 V. Same descent as Fig. 5: the platform sinks at
  ≈ −0.758 mm/s.
duration_s: 2.0
model:
  integrator: euler
  plant_step_s: 0.0001
initial:
  pose: [0, 0, 0.25, 0, 0, 0]
controller:
  kind: open_loop
  period_s: 0.001
  source: constant
  voltage_v: 0.0
bounds:
  - monotonic: {signal: pose.z, direction: decreasing, from_s: 0.005}
  - max: {signal: pose_rate.z, value: -0.00072, from_s: 0.2}
  - min: {signal: pose_rate.z, value: -0.00080}
  - max: {signal: pose.z, value: 0.2487, at_end: true}
  - leg_stroke: {}
