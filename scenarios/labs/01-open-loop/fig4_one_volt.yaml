name: lab1_fig4_one_volt
description: >
  Paper Fig. 4: a constant +1 V on every leg from X0 = [0, 0, 0.25, 0, 0, 0] (continuous-time
  model, rk4). The platform rises at the terminal speed where the back-EMF takes up the voltage
  not needed to carry the weight: ż = (1 V − V_hold)/(K_b·2πn/p)/J_z ≈ 5.39 mm/s.
duration_s: 2.0
model:
  integrator: rk4
controller:
  kind: open_loop
  period_s: 0.001
  source: constant
  voltage_v: 1.0
bounds:
  - monotonic: {signal: pose.z, direction: increasing, from_s: 0.01}
  - min: {signal: pose_rate.z, value: 0.0053, from_s: 0.2}
  - max: {signal: pose_rate.z, value: 0.0055}
  - leg_stroke: {}
