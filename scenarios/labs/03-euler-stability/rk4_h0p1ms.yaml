name: lab3_rk4_h0p1ms
description: >
  Paper Fig. 4 (a constant +1 V on every leg from home) with the rk4 integrator at a plant
  step h = 0.0001 s under a 1 ms controller period. The platform rises at the terminal speed
  (1 V − 0.1233 V)/(K_b·2πn/p)/J_z ≈ 5.39 mm/s whatever the integrator, as long as it is stable.
duration_s: 1.0
model:
  integrator: rk4
  plant_step_s: 0.0001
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
