name: laws_roll_step_computed_torque
description: >
  Law comparison: a 0.05 rad roll step at t = 0.1 s; the height must stay put; the inverse-dynamics feed-forward (point-mass platform, reflected actuator inertia and damping, eqs. 8–14) plus the leg PID.
compare: roll_step   # one table per task in the report's law comparison
duration_s: 1.0
controller:
  kind: computed_torque
  payload_mass_kg: 5.6           # platform + the legs' share at home
  rate_filter_hz: 25
  period_s: 0.001
  kp: 20000
  ki: 200000
  kd: 40
  anti_windup: clamp
reference:
  add:
    - step: {axis: roll, amplitude: 0.05, at_s: 0.1}
bounds:
  - final: {signal: pose.roll, value: 0.05, tolerance: 0.0002}
  - overshoot: {signal: pose.roll, max_percent: 5, start_s: 0.1}
  - settling_time: {signal: pose.roll, max_s: 0.15, band_percent: 2, start_s: 0.1}
  - max_abs: {signal: error.z, value: 0.0001}
  - leg_stroke: {}
