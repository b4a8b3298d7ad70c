name: pid_step_heave_pipelined
description: >
  pid_step_heave (the paper's per-leg PID, eq. 21, at 1 kHz, a 10 mm heave step at t = 0.1 s) in
  the pipelined mode of PROTOCOL.md §13 on every target: each command is applied one period
  after its sample, and each compact sample carries one leg's reference, round robin. At the
  step's sample every leg still applies the hold command (12 V at once in lockstep v1); leg 5
  (sample 100 carries its reference) saturates one period later and leg 4 six periods later,
  so the platform tilts by up to 0.62 mrad in roll and 0.61 mrad in yaw during the rise
  (lockstep v1: 1e-17). The step overshoots 0.71 % (0.62 % in lockstep v1) and settles in
  0.146 s (0.143 s).
duration_s: 1.0
link:
  mode: pipelined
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
  - max: {signal: voltage.*, value: 1.0, from_s: 0.1, to_s: 0.1}       # one period late: still the hold command
  - max: {signal: voltage.4, value: 1.0, from_s: 0.1, to_s: 0.105}     # leg 4's reference comes with sample 105
  - min: {signal: voltage.*, value: 11.99, from_s: 0.106, to_s: 0.106} # by then every leg saturates
  - max_abs: {signal: error.roll, value: 0.0007}                       # the round robin's tilt during the rise
  - max_abs: {signal: error.yaw, value: 0.0007}
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
  - overshoot: {signal: pose.z, max_percent: 0.75, start_s: 0.1}
  - rise_time: {signal: pose.z, max_s: 0.3, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.15, band_percent: 2, start_s: 0.1}
  - leg_stroke: {}
  - voltage_saturation: {}
