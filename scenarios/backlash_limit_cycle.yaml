name: backlash_limit_cycle
description: >
  backlash_unloaded_legs with the loop closed across the dead band: the leg lengths the PID sees
  come from linear scales on the legs (model.backlash.sensor: leg) instead of the motor
  encoders. The platform is held 80 mm off-centre (x = -0.08 m), where legs 1 and 2 carry almost
  no load, so their nuts float in the 0.2 mm band. The integral action winds the motor across
  the band until it catches the nut, the leg overshoots, the error changes sign and the motor
  crosses back: a limit cycle that never settles. From t = 1 s legs 1 and 2 swing between +0.127
  mm and -0.139 mm (peak to peak 0.266 mm = 1.33 b, a period of 47 ms: 21 cycles a second), and
  in every half second from t = 1 s the swing is 0.260-0.266 mm; the platform wobbles 0.35 mm
  peak to peak in x (|error.x| up to 0.18 mm). Without backlash the same loop settles to 0.6 µm.
  The loaded legs stay on their lower flanks, so the heave step itself is unchanged (overshoot
  3.0 %, rise 0.059 s, settled into 2 % in 0.10 s, final z within 2.4 µm). The bounds pin the
  swing of legs 1 and 2 within 1.1-1.5 b from t = 1 s and above b in the last half second (it
  keeps swinging), the x wobble and the heave step.
duration_s: 3.0
initial: {pose: [-0.08, 0, 0.25, 0, 0, 0]}
model:
  backlash: {width_m: 0.0002, sensor: leg}
controller:
  kind: pid
  period_s: 0.001
  kp: 20000
  ki: 200000
  kd: 40
  anti_windup: clamp
reference:
  add:
    - step: {axis: z, amplitude: 0.005, at_s: 0.1}
bounds:
  - peak_to_peak: {signal: leg_error.1, min: 2.2e-4, max: 3.0e-4, from_s: 1.0}   # 1.1-1.5 b
  - peak_to_peak: {signal: leg_error.2, min: 2.2e-4, max: 3.0e-4, from_s: 1.0}
  - peak_to_peak: {signal: leg_error.1, min: 2.0e-4, from_s: 2.5}   # still swinging by b at the end
  - peak_to_peak: {signal: leg_error.2, min: 2.0e-4, from_s: 2.5}
  - peak_to_peak: {signal: pose.x, max: 4.5e-4, from_s: 1.0}        # the platform's wobble in x
  - max_abs: {signal: error.x, value: 2.5e-4, from_s: 1.0}
  - overshoot: {signal: pose.z, max_percent: 5, start_s: 0.1}
  - rise_time: {signal: pose.z, max_s: 0.08, start_s: 0.1}
  - settling_time: {signal: pose.z, max_s: 0.15, band_percent: 2, start_s: 0.1}
  - final: {signal: pose.z, value: 0.255, tolerance: 2.0e-5}
  - leg_stroke: {}
