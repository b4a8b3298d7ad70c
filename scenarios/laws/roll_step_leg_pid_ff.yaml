name: laws_roll_step_leg_pid_ff
description: >
  Law comparison: a 0.05 rad roll step at t = 0.1 s; the height must stay put; the leg PID plus the back-EMF feed-forward K_b·(2πn/p)·ṙ (25 Hz rate filter) and the 0.1233 V hold term.
compare: roll_step   # one table per task in the report's law comparison
duration_s: 1.0
controller:
  kind: leg_pid_ff
  back_emf_v_s_per_m: 184.275   # K_b·2πn/p = 0.023463 V·s/rad · 2π·5 / 0.004 m
  rate_filter_hz: 25
  hold_v: 0.1233                # hold voltage at home (stewart-run inspect)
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
