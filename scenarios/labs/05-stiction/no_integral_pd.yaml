name: lab5_no_integral_pd
description: >
  Lab 5: the PID without integral action (PD) on the same sticky legs: the step settles
  and the legs stay stuck, a few micrometres short of the target (inside the friction band).
expect: pass
duration_s: 5.0
model:
  screw_friction:
    coulomb_n: 10
    static_n: 40
    stribeck_velocity_m_s: 0.0002
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 0
  kd: 40
  anti_windup: clamp
reference:
  add:
    - step: {axis: z, amplitude: 0.01, at_s: 0.1}
bounds:
  - max_abs: {signal: leg_rate.*, value: 1.0e-6, from_s: 1.0}
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
