name: backlash_limit_cycle
description: >
  backlash_unloaded_legs with the loop closed across the dead band: the leg lengths the PID
  sees come from linear scales on the legs (model.backlash.sensor: leg) instead of the motor
  encoders. The platform is held 80 mm off-centre (x = -0.08 m), where legs 1 and 2 carry
  almost no load, so their nuts float in the 0.2 mm band. The integral action winds the motor
  across the band until it catches the nut, the leg overshoots, the error changes sign and the
  motor crosses back: a limit cycle that never settles. Legs 1 and 2 swing between +0.12 mm and
  -0.14 mm (peak to peak 1.3 b, about four cycles a second) in every half second from t = 1 s
  on; the platform wobbles ±0.18 mm in x. Without backlash the same loop settles to 0.6 µm.
  The loaded legs stay on their lower flanks, so the heave step itself is unchanged. Marked
  `expect: fail`: its one bound asks leg 1 to settle within ±b/2 of its target (held for
  0.5 s) by t = 2.5 s, which the limit cycle never does; without backlash it passes.
expect: fail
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
  - settling_time: {signal: leg_error.1, target: 0.0, band: 1.0e-4, hold_s: 0.5, start_s: 1.0, max_s: 1.5}
