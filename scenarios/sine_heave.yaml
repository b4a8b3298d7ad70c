name: sine_heave
description: >
  Per-leg PID tracking a 5 mm, 1 Hz sine in heave around the home pose.
duration_s: 3.0
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 200000
  kd: 40
  anti_windup: clamp
reference:
  add:
    - sine: {axis: z, amplitude: 0.005, frequency_hz: 1.0}
bounds:
  - rms: {signal: error.z, max: 0.0002, from_s: 0.5}
  - max_abs: {signal: error.z, value: 0.0005, from_s: 0.5}
  - max: {signal: pose.z, value: 0.2555}
  - min: {signal: pose.z, value: 0.2445}
  - leg_stroke: {}
