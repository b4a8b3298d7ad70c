name: laws_roll_step_pose_pid
description: >
  Law comparison: a 0.05 rad roll step at t = 0.1 s; the height must stay put; the pose-space PID on forward kinematics (V = J·u) with doubled rotational gains.
compare: roll_step   # one table per task in the report's law comparison
duration_s: 1.0
controller:
  kind: pose_pid
  period_s: 0.001
  kp: [20000, 20000, 20000, 40000, 40000, 40000]   # x, y, z, roll, pitch, yaw
  ki: [200000, 200000, 200000, 400000, 400000, 400000]
  kd: 40
  anti_windup: clamp
reference:
  add:
    - step: {axis: roll, amplitude: 0.05, at_s: 0.1}
bounds:
  - final: {signal: pose.roll, value: 0.05, tolerance: 0.0002}
  - overshoot: {signal: pose.roll, max_percent: 5, start_s: 0.1}
  - settling_time: {signal: pose.roll, max_s: 0.15, band_percent: 2, start_s: 0.1}
  - max_abs: {signal: error.z, value: 0.00005}
  - leg_stroke: {}
