//! The DC-motor ball-screw actuator as the feed-forward laws model it (paper eqs. 8–14), in f32.
//!
//! Per leg, with gear ratio `n` (motor turns per screw turn) and screw lead `p`:
//! - motor speed `θ̇_m = (2πn/p)·L̇` (eq. 9);
//! - voltage `V = L·İ + R·I + K_b·θ̇_m` (eq. 8); the laws drop `L·İ` (`L/R ≈ 0.1 ms`, far below
//!   the controller period);
//! - force balance `M_a·L̈ + N_a·L̇ + K_a·F = K_t·I` (eq. 12) with `K_a = p/(2πn)`,
//!   `M_a = (2π/(n p))·(J_screw + n²·J_motor)`, `N_a = (2π/(n p))·(b_screw + n²·b_motor)`.
//!
//! Dividing eq. 12 by `K_a` gives the leg-space constants the laws use:
//! `M_a/K_a = (2π/p)²·(J_screw + n²·J_motor)` (reflected mass, kg),
//! `N_a/K_a = (2π/p)²·(b_screw + n²·b_motor)` (reflected damping, N·s/m) and
//! `K_t/K_a = K_t·2πn/p` (force per ampere, N/A).

use crate::codec::{CodecError, ConfigReader, ConfigWriter};
use crate::ConfigError;
use core::f32::consts::PI;

/// Motor, screw and drive constants of one leg (all six legs are alike). The defaults are
/// `stewart-model`'s default parameter set (Maxon RE 25 118743, SFU1204 screw, 5:1 gear); a test
/// keeps them equal.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct ActuatorModel {
    /// Terminal resistance `R`, Ω.
    pub resistance_ohm: f32,
    /// Torque constant `K_t`, N·m/A.
    pub torque_constant_nm_per_a: f32,
    /// Back-EMF constant `K_b`, V·s/rad.
    pub back_emf_constant_v_s_per_rad: f32,
    /// Gear ratio `n`, motor turns per screw turn.
    pub gear_ratio: f32,
    /// Screw lead `p`, m per screw turn.
    pub screw_lead_m: f32,
    /// Motor rotor inertia `J_motor`, kg·m².
    pub rotor_inertia_kg_m2: f32,
    /// Screw inertia `J_screw`, kg·m².
    pub screw_inertia_kg_m2: f32,
    /// Motor viscous friction `b_motor`, N·m·s/rad.
    pub motor_viscous_friction_nm_s_per_rad: f32,
    /// Screw viscous friction `b_screw`, N·m·s/rad.
    pub screw_viscous_friction_nm_s_per_rad: f32,
}

impl Default for ActuatorModel {
    fn default() -> Self {
        ActuatorModel {
            resistance_ohm: 2.18,
            torque_constant_nm_per_a: 0.0234,
            back_emf_constant_v_s_per_rad: 0.023_462_645,
            gear_ratio: 5.0,
            screw_lead_m: 0.004,
            rotor_inertia_kg_m2: 1.03e-6,
            screw_inertia_kg_m2: 2.4e-6,
            motor_viscous_friction_nm_s_per_rad: 1.0e-6,
            screw_viscous_friction_nm_s_per_rad: 1.0e-5,
        }
    }
}

/// Number of bytes [`ActuatorModel`] takes in a handshake.
pub const ACTUATOR_MODEL_BYTES: usize = 9 * 4;

impl ActuatorModel {
    fn fields(&self) -> [f32; 9] {
        [
            self.resistance_ohm,
            self.torque_constant_nm_per_a,
            self.back_emf_constant_v_s_per_rad,
            self.gear_ratio,
            self.screw_lead_m,
            self.rotor_inertia_kg_m2,
            self.screw_inertia_kg_m2,
            self.motor_viscous_friction_nm_s_per_rad,
            self.screw_viscous_friction_nm_s_per_rad,
        ]
    }

    /// Checks every constant: `R`, `K_t`, `K_b`, `n`, `p` finite and > 0; inertias and frictions
    /// finite and ≥ 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = [
            (self.resistance_ohm, "actuator.resistance_ohm"),
            (
                self.torque_constant_nm_per_a,
                "actuator.torque_constant_nm_per_a",
            ),
            (
                self.back_emf_constant_v_s_per_rad,
                "actuator.back_emf_constant_v_s_per_rad",
            ),
            (self.gear_ratio, "actuator.gear_ratio"),
            (self.screw_lead_m, "actuator.screw_lead_m"),
        ];
        for (value, field) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError::new(field, "must be a finite number > 0"));
            }
        }
        let non_negative = [
            (self.rotor_inertia_kg_m2, "actuator.rotor_inertia_kg_m2"),
            (self.screw_inertia_kg_m2, "actuator.screw_inertia_kg_m2"),
            (
                self.motor_viscous_friction_nm_s_per_rad,
                "actuator.motor_viscous_friction_nm_s_per_rad",
            ),
            (
                self.screw_viscous_friction_nm_s_per_rad,
                "actuator.screw_viscous_friction_nm_s_per_rad",
            ),
        ];
        for (value, field) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ConfigError::new(field, "must be a finite number >= 0"));
            }
        }
        Ok(())
    }

    /// Appends the nine constants in declaration order, f32 LE.
    pub(crate) fn encode(&self, writer: &mut ConfigWriter<'_>) -> Result<(), CodecError> {
        self.fields().iter().try_for_each(|v| writer.f32(*v))
    }

    /// Reads what [`ActuatorModel::encode`] wrote.
    pub(crate) fn decode(reader: &mut ConfigReader<'_>) -> Result<Self, CodecError> {
        Ok(ActuatorModel {
            resistance_ohm: reader.f32()?,
            torque_constant_nm_per_a: reader.f32()?,
            back_emf_constant_v_s_per_rad: reader.f32()?,
            gear_ratio: reader.f32()?,
            screw_lead_m: reader.f32()?,
            rotor_inertia_kg_m2: reader.f32()?,
            screw_inertia_kg_m2: reader.f32()?,
            motor_viscous_friction_nm_s_per_rad: reader.f32()?,
            screw_viscous_friction_nm_s_per_rad: reader.f32()?,
        })
    }

    /// Motor radians per metre of leg, `2πn/p` (eq. 9), rad/m.
    pub fn motor_rad_per_leg_m(&self) -> f32 {
        2.0 * PI * self.gear_ratio / self.screw_lead_m
    }

    /// Back-EMF reflected to the leg, `K_b·2πn/p`, V·s/m: the voltage a leg speed induces.
    pub fn back_emf_v_s_per_m(&self) -> f32 {
        self.back_emf_constant_v_s_per_rad * self.motor_rad_per_leg_m()
    }

    /// `(2π/p)²`, the factor that reflects screw-side rotary terms to the leg, rad²/m².
    fn reflection(&self) -> f32 {
        let rad_per_m = 2.0 * PI / self.screw_lead_m;
        rad_per_m * rad_per_m
    }

    /// Reflected actuator mass `M_a/K_a = (2π/p)²·(J_screw + n²·J_motor)`, kg.
    pub fn reflected_mass_kg(&self) -> f32 {
        let n = self.gear_ratio;
        self.reflection() * (self.screw_inertia_kg_m2 + n * n * self.rotor_inertia_kg_m2)
    }

    /// Reflected actuator damping `N_a/K_a = (2π/p)²·(b_screw + n²·b_motor)`, N·s/m.
    pub fn reflected_damping_n_s_per_m(&self) -> f32 {
        let n = self.gear_ratio;
        self.reflection()
            * (self.screw_viscous_friction_nm_s_per_rad
                + n * n * self.motor_viscous_friction_nm_s_per_rad)
    }

    /// Leg force per ampere `K_t/K_a = K_t·2πn/p`, N/A.
    pub fn force_per_current_n_per_a(&self) -> f32 {
        self.torque_constant_nm_per_a * self.motor_rad_per_leg_m()
    }

    /// The current a leg needs to push with `force_n` while moving at `rate_m_s` and accelerating
    /// at `acceleration_m_s2`: eq. (12) solved for `I`,
    /// `I = (F + (M_a/K_a)·L̈ + (N_a/K_a)·L̇) / (K_t/K_a)`, A.
    pub fn current_for_a(&self, force_n: f32, rate_m_s: f32, acceleration_m_s2: f32) -> f32 {
        (force_n
            + self.reflected_mass_kg() * acceleration_m_s2
            + self.reflected_damping_n_s_per_m() * rate_m_s)
            / self.force_per_current_n_per_a()
    }

    /// The voltage that drives `current_a` at leg speed `rate_m_s`: eq. (8) without `L·İ`,
    /// `V = R·I + K_b·(2πn/p)·L̇`, V.
    pub fn voltage_for_v(&self, current_a: f32, rate_m_s: f32) -> f32 {
        self.resistance_ohm * current_a + self.back_emf_v_s_per_m() * rate_m_s
    }
}
