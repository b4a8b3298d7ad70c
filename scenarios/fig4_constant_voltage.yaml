name: fig4_constant_voltage
description: >
  Paper Fig. 4: the continuous-time model (rk4) from X0 = [0, 0, 0.25, 0, 0, 0] under a constant
  +1 V on every leg. The platform rises at the terminal speed where the back-EMF balances the
  excess voltage: ż = (1 V − V_hold) / (K_b·2πn/p) / J_z = (1 − 0.1233) / 184.27 / 0.8832
  ≈ 5.39 mm/s (V_hold from `stewart-run inspect`, J_z the z column of J).
duration_s: 2.0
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
  - min: {signal: pose_rate.z, value: 0.0052, from_s: 0.2}
  - max: {signal: pose_rate.z, value: 0.0055}
  - min: {signal: pose.z, value: 0.26, at_end: true}
  - max_abs: {signal: pose.roll, value: 1.0e-9}
  - leg_stroke: {}
