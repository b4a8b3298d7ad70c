name: laws_six_dof_pose_pid
description: >
  Law comparison: minimum-jerk waypoints on all six axes plus a 2 Hz heave sine (the path of combined_6dof.yaml); the pose-space PID on forward kinematics (V = J·u) with doubled rotational gains.
compare: six_dof   # one table per task in the report's law comparison
duration_s: 4.0
controller:
  kind: pose_pid
  period_s: 0.001
  kp: [20000, 20000, 20000, 40000, 40000, 40000]   # x, y, z, roll, pitch, yaw
  ki: [200000, 200000, 200000, 400000, 400000, 400000]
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
  - rms: {signal: leg_error.*, max: 0.0002}
  - max_abs: {signal: leg_error.*, value: 0.0004}
  - rms: {signal: error.roll, max: 0.00009}     # the leg PID (six_dof_pid.yaml) reaches 0.000128 rad
  - rms: {signal: error.pitch, max: 0.00008}    # ... 0.000108 rad
  - rms: {signal: error.yaw, max: 0.00015}      # ... 0.000216 rad
  - final: {signal: pose.z, value: 0.25, tolerance: 0.0003}
  - leg_stroke: {}
