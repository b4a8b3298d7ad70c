name: stiction_hunting_heave
description: >
  The paper's PID (pid_step_heave's gains) on legs with screw-nut stiction (F_s = 40 N,
  F_c = 10 N, v_s = 0.2 mm/s): the 10 mm heave step still settles, then the integral hunts.
  Each leg sticks short of its target, the integral winds the voltage up to the breakaway
  voltage (0.123 + 0.474 V), the leg jumps past the target as the friction drops to its
  Coulomb level, sticks again, and the cycle repeats (slips near t = 1.5 s and 2.4 s). Expected
  to fail its "legs at rest" bound; the others pin the step and the hunting's amplitude.
expect: fail
duration_s: 3.0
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
  - max_abs: {signal: leg_rate.*, value: 1.0e-6, from_s: 1.0}   # fails: the legs never come to rest
  - max_abs: {signal: error.z, value: 2.0e-5, from_s: 0.5}      # the hunting stays within 20 µm
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
  - leg_stroke: {}
