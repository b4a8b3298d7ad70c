name: fig5_zero_voltage_continuous
description: >
  Paper Fig. 5: the continuous-time model (rk4 with a small step, h = 50 µs ≈ L/(2R)) under 0 V.
  The motors cannot carry the weight and the platform sinks, braked by the back-EMF of the
  short-circuited motors at ż = −V_hold / (K_b·2πn/p) / J_z = −0.1233 / 184.27 / 0.8832
  ≈ −0.758 mm/s.
duration_s: 2.0
model:
  integrator: rk4
  plant_step_s: 0.00005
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
