name: backlash_unloaded_legs
description: >
  The paper's PID (pid_step_heave's gains) with 0.2 mm of backlash in every screw-nut contact,
  the platform held 80 mm off-centre (x = -0.08 m), where legs 1 and 2 carry almost no load
  (0.27 N): a 5 mm heave step at t = 0.1 s. The encoders are on the motors, so the PID holds
  the motors at their targets, but the unloaded legs' nuts float in the dead band: the
  platform stays 0.26 mm off in x (0.64 mrad in pitch) with a 2.5 µm oscillation, for as long
  as the run lasts (without backlash it settles to 1.5 µm). The loaded legs stay on their
  lower flanks (gravity preloads them), so the heave step itself is unchanged.
duration_s: 3.0
initial: {pose: [-0.08, 0, 0.25, 0, 0, 0]}
model:
  backlash: {width_m: 0.0002}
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
  - min: {signal: error.x, value: 2.5e-4, from_s: 1.0}      # the offset lasts ...
  - max: {signal: error.x, value: 2.7e-4, from_s: 1.0}      # ... and stays below b
  - min: {signal: error.pitch, value: 6.0e-4, from_s: 1.0}
  - final: {signal: pose.z, value: 0.255, tolerance: 1.0e-5}
  - settling_time: {signal: pose.z, max_s: 0.5, band_percent: 2, start_s: 0.1}
  - leg_stroke: {}
