name: lab2_bad_too_much_integral
expect: fail
description: >
  Expected to fail: ki raised 25-fold to 5·10⁶ V/(m·s) with no derivative. The integrator
  keeps winding while the legs slew at the supply limit and the heave rings slowly: it has not
  settled into the 2 % band after 0.5 s and is still off by more than 0.1 mm at 1 s.
duration_s: 1.0
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 5000000
  kd: 0
  anti_windup: clamp
reference:
  add:
    - step: {axis: z, amplitude: 0.01, at_s: 0.1}
bounds:
  - overshoot: {signal: pose.z, max_percent: 10, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
  - final: {signal: pose.z, value: 0.26, tolerance: 0.0001}
  - voltage_saturation: {}
