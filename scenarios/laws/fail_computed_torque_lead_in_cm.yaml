name: laws_fail_computed_torque_lead_in_cm
description: >
  Meant to fail: the six-DOF comparison with the screw lead entered as 0.4 m instead of 0.004 m; the feed-forward is a hundredth of what the legs need, so the law tracks no better than the plain PID and misses the bounds of six_dof_computed_torque.yaml.
expect: fail
compare: six_dof   # one table per task in the report's law comparison
duration_s: 4.0
controller:
  kind: computed_torque
  payload_mass_kg: 5.6           # platform + the legs' share at home
  rate_filter_hz: 25
  actuator: {screw_lead_m: 0.4}   # wrong: the 4 mm lead typed in cm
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
  - rms: {signal: leg_error.*, max: 4e-05}
  - max_abs: {signal: leg_error.*, value: 0.0002}
  - final: {signal: pose.z, value: 0.25, tolerance: 0.0003}
  - leg_stroke: {}
