name: lab4_step_100hz
expect: pass
description: >
  The same gains at 100 Hz: g = kp·(T − τ(1 − e^(−T/τ)))/(K_b·2πn/p) = 0.65 (τ ≈ 4.5 ms, the
  legs' mechanical time constant). Passes in sim, where the voltage is applied at the sample
  instant. On the qemu target the firmware's answer arrives up to one period later
  (Algorithm 1, lines 17–18), which costs phase: compare its overshoot with sim's.
duration_s: 1.0
controller:
  kind: pid
  period_s: 0.01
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
