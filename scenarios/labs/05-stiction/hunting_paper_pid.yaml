name: lab5_hunting_paper_pid
description: >
  Lab 5: the paper's PID on legs with screw-nut stiction. The heave step settles, then the
  integral hunts: stick short of the target, wind up to breakaway, jump past, stick again.
expect: fail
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
  ki: 200000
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
