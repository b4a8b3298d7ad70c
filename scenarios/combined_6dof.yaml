name: combined_6dof
description: >
  A combined 6-DOF move through timed waypoints joined by minimum-jerk segments, plus a small
  heave sine on top; checks tracking on every axis and every leg.
duration_s: 4.0
controller:
  kind: pid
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
  - rms: {signal: error.*, max: 0.0005}
  - max_abs: {signal: leg_error.*, value: 0.001}
  - final: {signal: pose.z, value: 0.25, tolerance: 0.0003}
  - leg_stroke: {}
  - voltage_saturation: {}
