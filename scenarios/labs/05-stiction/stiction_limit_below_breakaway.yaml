name: lab5_stiction_limit_below_breakaway
description: >
  Lab 5, both effects: the paper's PID on the stiction of the hunting case (F_s = 40 N), through
  a driver that limits each leg's current to 0.25 A (10-bit PWM). The breakaway current at
  home is I_hold + F_s/(K_t/K_a) = 0.057 + 0.218 = 0.274 A: at 0.25 A a leg's force can exceed
  its hold force by only 35.6 N, so no leg ever breaks away. The legs stay exactly at rest at
  home with their currents at the limit, and the step never starts: the final height fails.
expect: fail
duration_s: 2.0
model:
  screw_friction:
    coulomb_n: 10
    static_n: 40
    stribeck_velocity_m_s: 0.0002
  driver:
    current_limit_a: 0.25
    pwm_bits: 10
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
  - max_abs: {signal: leg_rate.*, value: 0}                # exactly at rest, the whole run
  - max_abs: {signal: current.*, value: 0.2500000001}
  - min: {signal: driver_limiting.*, value: 1, from_s: 0.2}  # at the limit from the step on
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}  # fails: the platform stays at 0.25 m
