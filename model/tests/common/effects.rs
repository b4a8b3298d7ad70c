//! Set-ups and checks shared by the tests of the plant effects (screw friction, the driver,
//! backlash).

use stewart_model::{ActuatorConstants, Integrator, Params, Plant, PlantOptions, ScrewFriction};

/// The screw–nut friction of these tests: static level `F_s` (N) ≥ Coulomb level `F_c` (N),
/// and the Stribeck velocity (m/s).
pub const STATIC_N: f64 = 20.0;
pub const COULOMB_N: f64 = 12.0;
pub const STRIBECK_M_S: f64 = 1e-3;

/// [`STATIC_N`], [`COULOMB_N`] and [`STRIBECK_M_S`] on every leg.
pub fn screw_friction_on_every_leg() -> ScrewFriction {
    ScrewFriction {
        coulomb_n: [COULOMB_N; 6],
        static_n: [STATIC_N; 6],
        stribeck_velocity_m_s: [STRIBECK_M_S; 6],
    }
}

/// An exponential-integrator plant at rest at `params`' home pose, plant step `h`.
pub fn plant_at_home(params: &Params, h: f64, options: PlantOptions) -> Plant {
    let home = params.home.as_pose();
    Plant::with_options(params, Integrator::Exponential, h, home, [0.0; 6], options).unwrap()
}

/// The reversal that measures leg 1's backlash band (`width_m`) on a plant at rest without
/// gravity, its nut on the lower flank: `volts` on leg 1 for 0.1 s reverses its drive (the
/// motor, the encoder, travels back across the band before the leg moves), then 0 V for 0.2 s
/// (the motor brakes, the leg side coasts across the band). Every gap stays within ±b/2.
/// Returns the plant and the encoder travel at which the leg first moved (> 1 nm).
pub fn reverse_leg_1(mut p: Plant, h: f64, volts: f64, width_m: f64) -> (Plant, f64) {
    let leg_0 = p.outputs().leg_length_m[0];
    let encoder_0 = p.outputs().measured_leg_length_m[0];
    let n = (0.3 / h).round() as usize;
    let mut travel = None;
    for k in 0..n {
        let v = if k < n / 3 { volts } else { 0.0 };
        p.step(&[v, 0.0, 0.0, 0.0, 0.0, 0.0], h).unwrap();
        let o = p.outputs();
        let gap = p.backlash_gap_m()[0];
        assert!(gap.abs() <= 0.5 * width_m, "gap {gap} outside the band");
        if travel.is_none() && (o.leg_length_m[0] - leg_0).abs() > 1e-9 {
            travel = Some(encoder_0 - o.measured_leg_length_m[0]);
        }
    }
    (p, travel.expect("the leg never moved"))
}

/// Eq. 8 over one plant step of the exponential scheme, against which a current-limited
/// driver is checked: `I⁺ = I_ss + (I − I_ss)·e^{−hR/L}`, `I_ss = (V − K_b(2πn/p)·u⁺)/R` for
/// the applied voltage `V` and the rate `u⁺` that drives the back-EMF.
pub struct CurrentLimitCheck {
    actuator: ActuatorConstants,
    decay: f64,
    limit_a: f64,
}

impl CurrentLimitCheck {
    pub fn new(params: &Params, h: f64, limit_a: f64) -> CurrentLimitCheck {
        let actuator = ActuatorConstants::from_params(params);
        let decay = (-h * actuator.resistance_ohm / actuator.inductance_h).exp();
        CurrentLimitCheck {
            actuator,
            decay,
            limit_a,
        }
    }

    /// Asserts leg `leg`'s current after a plant step from `before_a`: within `I_max`, eq. 8's
    /// closed form for `applied_v` and `emf_rate_m_s` (1e-9 of `I_max`), and `I_max` (1e-12)
    /// where the driver reports `limiting`. Returns `limiting`.
    pub fn assert_step(
        &self,
        leg: usize,
        (before_a, after_a): (f64, f64),
        applied_v: f64,
        emf_rate_m_s: f64,
        limiting: bool,
    ) -> bool {
        let limit_a = self.limit_a;
        assert!(
            after_a.abs() <= limit_a * (1.0 + 1e-12),
            "leg {leg}: {after_a} A beyond {limit_a} A"
        );
        let a = &self.actuator;
        let steady = (applied_v - a.back_emf_v_s_per_m * emf_rate_m_s) / a.resistance_ohm;
        let closed_form = steady + (before_a - steady) * self.decay;
        assert!(
            (closed_form - after_a).abs() < 1e-9 * limit_a,
            "leg {leg}: eq. 8 gives {closed_form} A, the plant {after_a} A"
        );
        if limiting {
            assert!(
                (after_a.abs() - limit_a).abs() < 1e-12 * limit_a,
                "leg {leg}: limiting at {after_a} A, not {limit_a} A"
            );
        }
        limiting
    }
}
