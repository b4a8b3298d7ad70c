name: slurm_kp_kd
description: >
  The job-array batch of ci/slurm-test.sh: a heave step under encoder noise, a delayed
  measurement and link faults, over 4 proportional gains (grid) × 50 seeded draws of the
  derivative gain (random): 200 variants.
duration_s: 3.0
seed: 18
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
bounds:
  - final: {signal: pose.z, value: 0.255, tolerance: 0.0005}
  - max_abs: {signal: error.z, value: 0.0055}
sweep:
  grid:
    controller.kp: [10000, 20000, 30000, 40000]
  random:
    count: 50
    seed: 7
    params:
      controller.kd: {uniform: [20, 60]}
  metric: max_error_pose.z
