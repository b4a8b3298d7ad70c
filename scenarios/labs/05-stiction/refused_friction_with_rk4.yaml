name: lab5_refused_friction_with_rk4
description: >
  Lab 5: screw friction is modelled for the exponential integrator only; rk4 is refused.
duration_s: 1.0
model:
  integrator: rk4
  plant_step_s: 0.0001
  screw_friction:
    coulomb_n: 10
    static_n: 40
    stribeck_velocity_m_s: 0.0002
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 200000
  kd: 40
