name: lab1_hold_too_low
description: >
  Expected to fail: 0.11 V is 0.0133 V short of the hold voltage, so the platform sinks at
  ż = −0.0133/(K_b·2πn/p)/J_z ≈ −0.082 mm/s and leaves the ±0.1 mm band around home after
  about 1.2 s.
expect: fail
duration_s: 2.0
model:
  integrator: rk4
controller:
  kind: open_loop
  period_s: 0.001
  source: constant
  voltage_v: 0.11
bounds:
  - final: {signal: pose.z, value: 0.25, tolerance: 0.0001}
