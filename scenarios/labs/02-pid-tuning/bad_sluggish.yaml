name: lab2_bad_sluggish
expect: fail
description: >
  Expected to fail: P only with kp = 500 V/m. Each millimetre of error gives only 0.5 V,
  so the legs creep (back-EMF 184 V·s/m: about 2.7 mm/s per mm of error) and the weight
  needs a standing error of V_hold/kp ≈ 0.25 mm: never settles, final value off.
duration_s: 1.0
controller:
  kind: pid
  period_s: 0.001
  kp: 500
  ki: 0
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
