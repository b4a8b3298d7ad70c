name: saturation_heave
description: >
  A 40 mm heave step with a stiff PID: the command saturates at the 12 V supply, so the platform
  slews at the motors' no-load speed ((12 − 0.12) V / (K_b·2πn/p) / J_z ≈ 73 mm/s) before it
  settles; the clamp anti-windup keeps the overshoot small.
duration_s: 1.5
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 200000
  kd: 40
  anti_windup: clamp
  output_limit_v: 12
reference:
  add:
    - step: {axis: z, amplitude: 0.04, at_s: 0.1}
bounds:
  - voltage_saturation: {}
  - max: {signal: pose_rate.z, value: 0.074}
  - rise_time: {signal: pose.z, max_s: 0.6, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 1.0, band: 0.0005, start_s: 0.1}
  - overshoot: {signal: pose.z, max_percent: 5, start_s: 0.1}
  - leg_stroke: {}
