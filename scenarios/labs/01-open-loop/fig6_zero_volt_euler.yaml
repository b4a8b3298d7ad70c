name: lab1_fig6_zero_volt_euler
description: >
  Paper Figs. 5–6: 0 V on every leg with the paper's discrete model (forward Euler, eqs. 16–20,
  h = 0.1 ms). The motors are short-circuited: the platform sinks, braked by the back-EMF, at
  ż = −V_hold/(K_b·2πn/p)/J_z ≈ −0.758 mm/s.
duration_s: 2.0
model:
  integrator: euler
  plant_step_s: 0.0001
controller:
  kind: open_loop
  period_s: 0.001
  source: constant
  voltage_v: 0.0
bounds:
  - monotonic: {signal: pose.z, direction: decreasing, from_s: 0.005}
  - max: {signal: pose_rate.z, value: -0.00072, from_s: 0.2}
  - min: {signal: pose_rate.z, value: -0.00080}
  - leg_stroke: {}
