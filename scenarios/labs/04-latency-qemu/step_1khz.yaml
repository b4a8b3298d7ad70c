name: lab4_step_1khz
expect: pass
description: >
  The lab-2 tuning at 1 kHz: per-sample loop gain g = kp·(T − τ(1 − e^(−T/τ)))/(K_b·2πn/p) = 0.011 (τ ≈ 4.5 ms, the legs' mechanical time constant).
duration_s: 1.0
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
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
