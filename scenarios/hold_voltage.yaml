name: hold_voltage
description: >
  Open loop at the hold voltage of the home pose (`stewart-run inspect --pose 0,0,0.25,0,0,0`
  prints 0.1233 V): the motors carry the platform's weight and it stays put.
duration_s: 2.0
model:
  integrator: rk4
controller:
  kind: open_loop
  period_s: 0.001
  source: constant
  voltage_v: 0.1233
bounds:
  - final: {signal: pose.z, value: 0.25, tolerance: 0.0005}
  - max_abs: {signal: pose_rate.z, value: 0.001}
  - max_abs: {signal: pose.roll, value: 0.0001}
  - leg_stroke: {}
