name: kp_grid_noise
description: >
  Heave step under encoder noise and a delayed measurement, swept over the proportional gain
  (grid) and Monte Carlo draws of the derivative gain and the payload (random, seeded).
duration_s: 0.3
seed: 11
controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40, anti_windup: clamp}
reference:
  add:
    - step: {axis: z, amplitude: 0.005, at_s: 0.05}
faults:
  sensor:
    noise_leg_length_m: 2.0e-6
    delay_samples: 1
  link:
    drop: {probability: 0.002}
    corrupt: {probability: 0.002, bits: 2}
  payload: [{at_s: 0.2, mass_kg: 0.3}]
bounds:
  - final: {signal: pose.z, value: 0.255, tolerance: 0.0005}
  - max_abs: {signal: error.z, value: 0.0055}
sweep:
  grid:
    controller.kp: [10000, 20000, 40000]
  random:
    count: 3
    seed: 5
    params:
      controller.kd: {uniform: [20, 60]}
  metric: max_error_pose.z
