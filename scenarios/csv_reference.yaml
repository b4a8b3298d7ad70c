name: csv_reference
description: >
  Per-leg PID following a reference pose read from a CSV file (trajectories/nod.csv: a 0.5 Hz
  nod in heave and pitch sampled every 50 ms, linearly interpolated).
duration_s: 3.0
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 200000
  kd: 40
  anti_windup: clamp
reference:
  csv: trajectories/nod.csv
bounds:
  - rms: {signal: error.z, max: 0.0001}
  - rms: {signal: error.pitch, max: 0.0005}
  - max_abs: {signal: leg_error.*, value: 0.0003}
  - final: {signal: pose.z, value: 0.258, tolerance: 0.0005}
  - leg_stroke: {}
