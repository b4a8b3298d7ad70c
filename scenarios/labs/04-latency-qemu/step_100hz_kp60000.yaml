name: lab4_step_100hz_kp60000
expect: fail
description: >
  Expected to fail, even in sim: kp tripled at 100 Hz. The sampled loop's gain per period,
  g = kp·(T − τ(1 − e^(−T/τ)))/(K_b·2πn/p) with the legs' mechanical time constant τ ≈ 4.5 ms,
  is 1.95: the step rings and does not settle within 0.5 s (kp = 40000, g = 1.30, still passes).
duration_s: 1.0
controller:
  kind: pid
  period_s: 0.01
  kp: 60000
  ki: 200000
  kd: 40
  anti_windup: clamp
reference:
  add:
    - step: {axis: z, amplitude: 0.01, at_s: 0.1}
bounds:
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
