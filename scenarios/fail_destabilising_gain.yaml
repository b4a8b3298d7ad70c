name: fail_destabilising_gain
description: >
  Meant to fail: a proportional gain ten times too high for a 100 Hz loop (the UART rate of the
  paper's setup). The sampled loop is unstable and ends in a ±12 V limit cycle instead of holding
  the home pose.
expect: fail
duration_s: 1.0
controller:
  kind: pid
  period_s: 0.01
  kp: 200000
  ki: 0
  kd: 0
reference:
  add:
    - step: {axis: z, amplitude: 0.002, at_s: 0.05}
bounds:
  - rms: {signal: error.z, max: 0.0001, from_s: 0.5}
  - max_abs: {signal: leg_error.*, value: 0.005}
