//! The `faults:` section of a scenario as written in YAML (serde types, unknown keys denied).
//! Checks and defaults are applied by [`super::resolve`]; every key is documented in
//! scenarios/README.md ("Fault injection").

use serde::Deserialize;
use serde_saphyr::Spanned;

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultsSpec {
    #[serde(default)]
    pub sensor: SensorSpec,
    #[serde(default)]
    pub link: LinkSpec,
    /// Actuator faults, each from a time on.
    #[serde(default)]
    pub actuator: Vec<Spanned<ActuatorSpec>>,
    /// Supply-voltage schedule: from `at_s` the H-bridges clip to ±`voltage_v`.
    #[serde(default)]
    pub supply: Vec<Spanned<SupplyStepSpec>>,
    /// Payload schedule: from `at_s` the platform carries `mass_kg` more than its own mass.
    #[serde(default)]
    pub payload: Vec<Spanned<PayloadStepSpec>>,
}

/// One σ for every leg, or one per leg.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged)]
pub enum PerLeg {
    All(f64),
    Each([f64; 6]),
}

impl PerLeg {
    pub fn values(self) -> [f64; 6] {
        match self {
            PerLeg::All(v) => [v; 6],
            PerLeg::Each(v) => v,
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Gaussian noise σ on the measured leg lengths the controller receives, m.
    pub noise_leg_length_m: Option<Spanned<PerLeg>>,
    /// Encoder resolution override (`drive.encoder_counts_per_motor_rev`), counts per motor rev.
    pub encoder_counts_per_rev: Option<Spanned<u32>>,
    /// The controller receives the measurement taken this many samples earlier.
    pub delay_samples: Option<Spanned<u32>>,
    /// The same delay in seconds (a whole number of controller periods).
    pub delay_s: Option<Spanned<f64>>,
}

/// Which way a link fault hits.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkDirection {
    /// PlantSample frames (plant → controller).
    ToController,
    /// Command frames (controller → plant).
    ToPlant,
    #[default]
    Both,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub drop: Option<Spanned<LinkFaultSpec>>,
    pub corrupt: Option<Spanned<LinkFaultSpec>>,
    pub delay: Option<Spanned<LinkFaultSpec>>,
}

/// A link fault: random with `probability` per frame, and/or on the first transmission of
/// the samples listed in `at_samples`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFaultSpec {
    #[serde(default)]
    pub probability: f64,
    #[serde(default)]
    pub at_samples: Vec<u64>,
    #[serde(default)]
    pub direction: LinkDirection,
    /// `corrupt`: bits flipped in the encoded frame (default 1).
    pub bits: Option<u32>,
    /// `delay`: how late the frame arrives, s.
    pub delay_s: Option<f64>,
}

/// One actuator fault; exactly one of `stuck_v`, `drive_gain`, `torque_constant_scale`,
/// `extra_friction_nm_s_per_rad`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// Legs 1..=6 the fault hits: required for `stuck_v` and `drive_gain`; the motor-model
    /// faults (`torque_constant_scale`, `extra_friction_nm_s_per_rad`) hit every leg without it.
    pub legs: Option<Spanned<Vec<u8>>>,
    #[serde(default)]
    pub from_s: f64,
    /// The leg's voltage is forced to this value, V.
    pub stuck_v: Option<f64>,
    /// The leg receives this fraction of the commanded voltage (a weak driver).
    pub drive_gain: Option<f64>,
    /// The motor's torque and back-EMF constants scaled by this, together (a demagnetised
    /// motor), on `legs` or every leg.
    pub torque_constant_scale: Option<f64>,
    /// Added to the motor's viscous friction on `legs` or every leg, N·m·s/rad.
    pub extra_friction_nm_s_per_rad: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupplyStepSpec {
    pub at_s: f64,
    pub voltage_v: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadStepSpec {
    pub at_s: f64,
    pub mass_kg: f64,
}
