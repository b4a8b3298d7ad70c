//! The paper's open-loop responses (Figs. 4–6) against closed-form statics and steady states:
//! the hold voltage keeps the platform at rest, +1 V lifts it at the steady speed of the
//! motor-and-load balance, 0 V lets it sink at the back-EMF-braked terminal speed.
// Index loops over 6-element arrays mirror the matrix formulas.
#![allow(clippy::needless_range_loop)]

use stewart_model::{hold_voltages, inverse_kinematics, Geometry, Integrator, Params, Plant};

/// Actuator numbers derived here from the parameters (eqs. 9, 12), independently of the crate.
struct Drive {
    /// 2πn/p, rad/m.
    motor_rad_per_m: f64,
    /// K_a = p/(2πn), m/rad.
    k_a: f64,
    /// N_a/K_a, N·s/m.
    friction_n_s_per_m: f64,
}

fn drive(params: &Params) -> Drive {
    let two_pi = 2.0 * std::f64::consts::PI;
    let (n, p) = (params.drive.gear_ratio, params.screw.lead_m);
    let motor_rad_per_m = two_pi * n / p;
    Drive {
        motor_rad_per_m,
        k_a: 1.0 / motor_rad_per_m,
        friction_n_s_per_m: (two_pi / p).powi(2)
            * (params.screw.viscous_friction_nm_s_per_rad
                + n * n * params.motor.viscous_friction_nm_s_per_rad),
    }
}

/// Vertical component of the leg unit vectors at `pose` (all equal for a pure-z pose).
fn leg_vertical_component(params: &Params, pose: &[f64; 6]) -> f64 {
    inverse_kinematics(&Geometry::from_params(params), pose).unit[0][2]
}

/// Static leg force at `pose`, from the hold voltage: F = (K_t/K_a)·V_hold/R.
fn static_leg_force_n(params: &Params, pose: &[f64; 6]) -> f64 {
    let v = hold_voltages(params, pose).unwrap()[0];
    params.motor.torque_constant_nm_per_a / drive(params).k_a * v / params.motor.resistance_ohm
}

#[test]
fn hold_voltage_is_a_fraction_of_a_volt_and_symmetric() {
    let params = Params::default();
    let v = hold_voltages(&params, &params.home.as_pose()).unwrap();
    for vi in v {
        assert!(vi > 0.01 && vi < 1.0, "hold voltage {vi} V");
        assert!((vi - v[0]).abs() < 1e-12);
    }
    // Statics by hand for the symmetric home pose: six equal vertical leg-force components
    // carry the platform weight plus the legs' share (virtual work along z: F·n_z·6 = ∂U/∂z).
    let g = params.gravity_m_s2;
    let home = params.home.as_pose();
    let n_z = leg_vertical_component(&params, &home);
    let l = inverse_kinematics(&Geometry::from_params(&params), &home).length_m[0];
    let leg = &params.leg;
    // U_leg = g(m₁d₁ + m₂(l − d₂))·n_z with n_z = z/l; ∂/∂z at fixed x, y of every joint pair.
    let horizontal_sq = l * l - home[2] * home[2];
    let dnz_dz = horizontal_sq / l.powi(3);
    let dl_dz = n_z;
    let d_u_leg = g
        * ((leg.lower_mass_kg * leg.lower_com_from_base_joint_m
            + leg.upper_mass_kg * (l - leg.upper_com_from_platform_joint_m))
            * dnz_dz
            + leg.upper_mass_kg * dl_dz * n_z);
    let weight_share = (params.platform.mass_kg * g + 6.0 * d_u_leg) / (6.0 * n_z);
    let force = static_leg_force_n(&params, &home);
    assert!(
        (force - weight_share).abs() < 1e-9 * weight_share,
        "{force} vs {weight_share}"
    );
}

#[test]
fn hold_voltage_keeps_the_platform_at_rest() {
    let params = Params::default();
    let home = params.home.as_pose();
    let v = hold_voltages(&params, &home).unwrap();
    let mut plant = Plant::new(&params, Integrator::Rk4, 5e-5, home, [0.0; 6]).unwrap();
    for _ in 0..100 {
        plant.step(&v, 0.01).unwrap();
    }
    let s = plant.state();
    assert!((s.t_s - 1.0).abs() < 1e-12);
    for k in 0..6 {
        assert!(
            (s.pose[k] - home[k]).abs() < 1e-6,
            "coordinate {k} drifted to {}",
            s.pose[k]
        );
    }
    // The currents settle to the hold current V/R.
    for i in 0..6 {
        let hold_a = v[i] / params.motor.resistance_ohm;
        assert!((s.current_a[i] - hold_a).abs() < 1e-6 * hold_a);
    }
}

/// Run `volts` on all legs from home for `duration_s` and return (pose, pose rate).
fn run_constant(
    params: &Params,
    integrator: Integrator,
    h: f64,
    volts: f64,
    duration_s: f64,
) -> ([f64; 6], [f64; 6]) {
    let mut plant = Plant::new(params, integrator, h, params.home.as_pose(), [0.0; 6]).unwrap();
    let periods = (duration_s / 0.01).round() as usize;
    for _ in 0..periods {
        plant.step(&[volts; 6], 0.01).unwrap();
    }
    (plant.state().pose, plant.state().pose_rate)
}

/// Steady leg speed under a constant voltage V (eqs. 8–14 with İ = 0, L̈ = 0):
/// V = R·I + K_b(2πn/p)·L̇ and (K_t/K_a)·I − (N_a/K_a)·L̇ = F_static, so
/// L̇ = (V − R·K_a·F_static/K_t) / (K_b·2πn/p + R·K_a·(N_a/K_a)/K_t).
fn steady_leg_speed(params: &Params, volts: f64, pose: &[f64; 6]) -> f64 {
    let d = drive(params);
    let (r, k_t, k_b) = (
        params.motor.resistance_ohm,
        params.motor.torque_constant_nm_per_a,
        params.motor.back_emf_constant_v_s_per_rad,
    );
    let f = static_leg_force_n(params, pose);
    (volts - r * d.k_a * f / k_t)
        / (k_b * d.motor_rad_per_m + r * d.k_a * d.friction_n_s_per_m / k_t)
}

#[test]
fn one_volt_lifts_the_platform_at_the_steady_speed() {
    let params = Params::default();
    let (pose, rate) = run_constant(&params, Integrator::Rk4, 5e-5, 1.0, 0.3);
    assert!(pose[2] > params.home.z_m + 1e-3, "z = {}", pose[2]);
    let expected = steady_leg_speed(&params, 1.0, &pose) / leg_vertical_component(&params, &pose);
    assert!(expected > 0.0);
    assert!(
        (rate[2] - expected).abs() < 0.01 * expected,
        "ż = {} vs {expected}",
        rate[2]
    );
    // Pure heave: the symmetric layout and load give no other motion.
    for k in [0, 1, 3, 4, 5] {
        assert!(pose[k].abs() < 1e-9 && rate[k].abs() < 1e-9);
    }
}

#[test]
fn zero_volts_sink_at_the_back_emf_braked_terminal_speed() {
    let params = Params::default();
    let (pose, rate) = run_constant(&params, Integrator::Rk4, 5e-5, 0.0, 0.3);
    // Closed form: shorted motor, steady state, F_static = c·(−L̇) with
    // c = (K_t·K_b/R)·(2πn/p)² + N_a/K_a; ż = L̇/n_z.
    let d = drive(&params);
    let m = &params.motor;
    let c = m.torque_constant_nm_per_a * m.back_emf_constant_v_s_per_rad / m.resistance_ohm
        * d.motor_rad_per_m.powi(2)
        + d.friction_n_s_per_m;
    let model = stewart_model::Model::new(&params).unwrap();
    let crate_c = model.actuator().short_circuit_damping_n_s_per_m();
    assert!((crate_c - c).abs() < 1e-9 * c, "{crate_c} vs {c}");
    let terminal = -static_leg_force_n(&params, &pose) / c / leg_vertical_component(&params, &pose);
    assert!(
        terminal < 0.0 && terminal > -5e-3,
        "sinks slowly: {terminal} m/s"
    );
    assert!(
        (rate[2] - terminal).abs() < 0.01 * terminal.abs(),
        "ż = {} vs {terminal}",
        rate[2]
    );
    assert!(pose[2] < params.home.z_m);
}

#[test]
fn every_integrator_reproduces_the_sinking_speed() {
    // The paper's Figs. 5 (continuous) and 6 (discrete) show the same response.
    let params = Params::default();
    let (_, reference) = run_constant(&params, Integrator::Rk4, 5e-5, 0.0, 0.2);
    for (integrator, h) in [
        (Integrator::Euler, 5e-5),
        (Integrator::Exponential, 1e-3),
        (Integrator::Exponential, 1e-2),
    ] {
        let (_, rate) = run_constant(&params, integrator, h, 0.0, 0.2);
        assert!(
            (rate[2] - reference[2]).abs() < 0.01 * reference[2].abs(),
            "{integrator} at h = {h}: ż = {} vs {}",
            rate[2],
            reference[2]
        );
    }
}

#[test]
fn outputs_agree_with_kinematics_statics_and_the_encoder() {
    let params = Params::default();
    let home = params.home.as_pose();
    let g = Geometry::from_params(&params);
    let mut plant = Plant::new(&params, Integrator::Rk4, 5e-5, home, [0.0; 6]).unwrap();
    let v = hold_voltages(&params, &home).unwrap();
    for _ in 0..10 {
        plant.step(&v, 0.01).unwrap();
    }
    // Settled at the hold: the actuator force is the static force of every leg.
    let held = plant.outputs();
    let static_force = static_leg_force_n(&params, &home);
    for f in held.actuator_force_n {
        assert!(
            (f - static_force).abs() < 1e-6 * static_force,
            "{f} vs {static_force}"
        );
    }
    // Lift unevenly, then compare the outputs with IK, J·Ẋ and the encoder resolution.
    let mut volts = v;
    volts[1] += 2.0;
    volts[4] -= 1.0;
    for _ in 0..20 {
        plant.step(&volts, 0.01).unwrap();
    }
    let out = plant.outputs();
    assert_eq!(out.t_s, plant.state().t_s);
    let legs = inverse_kinematics(&g, &out.pose);
    let j = stewart_model::jacobian(&g, &out.pose);
    let resolution = params.screw.lead_m
        / (params.drive.gear_ratio * f64::from(params.drive.encoder_counts_per_motor_rev));
    assert!((resolution - 0.4e-6).abs() < 1e-18);
    for i in 0..6 {
        assert!((out.leg_length_m[i] - legs.length_m[i]).abs() < 1e-15);
        let rate: f64 = (0..6).map(|k| j[i][k] * out.pose_rate[k]).sum();
        assert!((out.leg_rate_m_s[i] - rate).abs() < 1e-12);
        // The encoder reads whole counts from the retracted end, never more than the truth.
        let counts = (out.measured_leg_length_m[i] - params.leg.stroke_min_m) / resolution;
        assert!((counts - counts.round()).abs() < 1e-6, "{counts}");
        let lag = out.leg_length_m[i] - out.measured_leg_length_m[i];
        assert!((-1e-12..resolution).contains(&lag), "{lag}");
    }
    assert!(out.leg_rate_m_s[1] > 0.0 && out.leg_rate_m_s[4] < out.leg_rate_m_s[1]);
}
