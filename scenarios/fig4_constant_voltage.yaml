name: fig4_constant_voltage
description: >
  Paper Fig. 4: the continuous-time model (rk4) from X0 = [0, 0, 0.25, 0, 0, 0] under a
  constant +1 V on every leg. The platform rises steadily.
duration_s: 1.0
model:
  integrator: rk4
initial:
  pose: [0, 0, 0.25, 0, 0, 0]
controller:
  kind: open_loop
  period_s: 0.001
  source: constant
  voltage_v: 1.0
bounds:
  - monotonic: {signal: pose.z, direction: increasing, from_s: 0.01}
  - min: {signal: pose.z, value: 0.26, at_end: true}
  - leg_stroke: {}
