name: lab5_refused_current_limit_with_rk4
description: >
  Lab 5: refused by design (exit 2): the driver's current limit is held in the exponential
  step's closed-form current, which rk4 does not have.
duration_s: 0.1
model:
  integrator: rk4
  plant_step_s: 0.0001
  driver:
    current_limit_a: 0.3
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 200000
  kd: 40
