name: laws_six_dof_leg_pid_ff
description: >
  Law comparison: minimum-jerk waypoints on all six axes plus a 2 Hz heave sine (the path of combined_6dof.yaml); the leg PID plus the back-EMF feed-forward K_b·(2πn/p)·ṙ (25 Hz rate filter) and the 0.1233 V hold term.
compare: six_dof   # one table per task in the report's law comparison
duration_s: 4.0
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
  waypoints:
    interpolation: minimum_jerk
    points:
      - {t_s: 0.0, pose: [0, 0, 0.25, 0, 0, 0]}
      - {t_s: 1.0, pose: [0.01, -0.01, 0.26, 0.03, -0.02, 0.05]}
      - {t_s: 2.0, pose: [-0.01, 0.01, 0.255, -0.03, 0.03, -0.05]}
      - {t_s: 3.0, pose: [0, 0, 0.25, 0, 0, 0]}
  add:
    - sine: {axis: z, amplitude: 0.002, frequency_hz: 2.0, start_s: 0.5}
bounds:
  - rms: {signal: leg_error.*, max: 5e-05}
  - max_abs: {signal: leg_error.*, value: 0.00025}
  - final: {signal: pose.z, value: 0.25, tolerance: 0.0003}
  - leg_stroke: {}
