# stewart-model default parameter set (the same values as `Params::default()`; a test keeps
# them equal). Every field is required; unknown fields are errors. Override single values with
# `Params::set_path("motor.resistance_ohm", 2.5)`. Units are in the names.
geometry:
  base_radius_m: 0.2                 # design choice: 400 mm lab-scale base joint circle
  platform_radius_m: 0.12            # design choice: 240 mm platform joint circle
  base_pair_separation_deg: 20.0     # design choice: angle between the two joints of a base pair
  platform_pair_separation_deg: 20.0 # design choice: same on the platform (pairs at 60° + 120°k)
home:                                # the paper's initial pose X = [0, 0, 0.25, 0, 0, 0] (Sec. IV)
  x_m: 0.0
  y_m: 0.0
  z_m: 0.25
  roll_rad: 0.0
  pitch_rad: 0.0
  yaw_rad: 0.0
platform:
  mass_kg: 4.0                       # estimate: Al disc Ø300 × 10 mm (1.9 kg) + 2.1 kg payload
  inertia_xx_kg_m2: 0.0225           # thin disc r = 0.15 m: m·r²/4
  inertia_yy_kg_m2: 0.0225           # m·r²/4
  inertia_zz_kg_m2: 0.045            # m·r²/2
leg:
  lower_mass_kg: 0.6                 # estimate: RE 25 motor (130 g), gear stage, tube, screw
  lower_com_from_base_joint_m: 0.08  # estimate
  lower_transverse_inertia_kg_m2: 0.002    # rod: 0.6 kg · (0.2 m)² / 12
  upper_mass_kg: 0.25                # estimate: piston rod, ball nut, top joint
  upper_com_from_platform_joint_m: 0.09    # estimate
  upper_transverse_inertia_kg_m2: 0.000675 # rod: 0.25 kg · (0.18 m)² / 12
  stroke_min_m: 0.23                 # design choice: retracted joint-to-joint length
  stroke_max_m: 0.35                 # design choice: 120 mm stroke; home length is 0.2831 m
motor:                               # Maxon RE 25, order no. 118743 (12 V), datasheet
  resistance_ohm: 2.18               # terminal resistance
  inductance_h: 0.000238             # terminal inductance 0.238 mH
  torque_constant_nm_per_a: 0.0234   # 23.4 mNm/A
  back_emf_constant_v_s_per_rad: 0.023462645173252382  # speed constant 407 rpm/V: 60/(2π·407)
  rotor_inertia_kg_m2: 1.03e-6       # 10.3 g·cm²
  viscous_friction_nm_s_per_rad: 1.0e-6    # estimate: no-load friction (~1 mNm) / no-load speed (~500 rad/s)
screw:
  lead_m: 0.004                      # SFU1204 ball screw: 4 mm lead
  inertia_kg_m2: 2.4e-6              # steel Ø12 × 150 mm: m·r²/2
  viscous_friction_nm_s_per_rad: 1.0e-5    # estimate: ball screw with light preload
drive:
  gear_ratio: 5.0                    # design choice: one 5:1 spur stage (motor turns per screw turn)
  supply_voltage_v: 12.0             # RE 25 nominal voltage; commands are clipped to ±12 V
  encoder_counts_per_motor_rev: 2000 # 500-CPT encoder in quadrature: resolution 0.4 µm of leg
leg_motors:                          # per-leg motor deviations (faults); optional, neutral here
  torque_constant_scale: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]                 # K_t and K_b together, legs 1..6
  extra_viscous_friction_nm_s_per_rad: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # added motor friction, legs 1..6
gravity_m_s2: 9.80665                # standard gravity, along −z of the base frame
