name: lab3_euler_h0p2ms
expect: fail
description: >
  Paper Fig. 4 (a constant +1 V on every leg from home) with the euler integrator at a plant
  step h = 0.0002 s under a 1 ms controller period. The platform rises at the terminal speed
  (1 V − 0.1233 V)/(K_b·2πn/p)/J_z ≈ 5.39 mm/s whatever the integrator, as long as it is stable.
  Expected to fail: at h = 0.2 ms, just below 2L/R = 0.218 ms, forward Euler is stable but its
  current rings (factor 1 − hR/L = −0.83 per step) and peaks at 0.54 A, above the 0.46 A that
  1 V can drive through 2.18 Ω at all; rk4 gives 0.395 A. The speed and height bounds still
  hold: only the current bound catches it.
duration_s: 1.0
model:
  integrator: euler
  plant_step_s: 0.0002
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
