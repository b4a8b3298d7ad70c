//! Why a plant step failed ([`PlantError`]) or a plant cannot be set up ([`ModelError`]).

use super::{DivergenceReason, PlantState};
use crate::backlash::BacklashError;
use crate::driver::DriverError;
use crate::friction::ScrewFrictionError;
use crate::integrator::Integrator;
use crate::params::ParamError;
use crate::stroke::StrokeViolation;

/// A plant step failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// The integration diverged or left the physical envelope.
    #[error(
        "plant diverged at t = {t_s:.6} s (integrator {integrator}, plant step h = {:.4} ms): \
         {reason}; {advice}",
        plant_step_s * 1e3
    )]
    Diverged {
        /// Time of the offending state, s.
        t_s: f64,
        /// The offending state (boxed to keep `Result<(), PlantError>` small).
        state: Box<PlantState>,
        /// What was wrong.
        reason: DivergenceReason,
        /// The integrator in use.
        integrator: Integrator,
        /// The plant step, s.
        plant_step_s: f64,
        /// What to change.
        advice: String,
    },
    /// The controller period is not a whole number of plant steps.
    #[error(
        "controller period {period_s} s is not a positive integer multiple of the plant step \
         {plant_step_s} s; choose a plant_step that divides the period"
    )]
    PeriodNotMultipleOfStep {
        /// Controller period, s.
        period_s: f64,
        /// Plant step, s.
        plant_step_s: f64,
    },
    /// A commanded voltage is NaN or infinite.
    #[error("commanded voltage of leg {} is {value_v}; voltages must be finite", .leg + 1)]
    NonFiniteVoltage {
        /// Leg index.
        leg: usize,
        /// The value, V.
        value_v: f64,
    },
}

/// A plant (or a hold-voltage computation) cannot be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The parameter set is invalid.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// The plant step is not a positive finite number.
    #[error("plant step {plant_step_s} s must be a positive finite number")]
    InvalidPlantStep {
        /// The value, s.
        plant_step_s: f64,
    },
    /// The plant step is beyond the integrator's stability limit.
    #[error(
        "plant step {:.4} ms is too large for integrator {integrator}: it is stable only for \
         h < {limit_factor}·L/R = {:.4} ms (L = {:.4} mH, R = {resistance_ohm} Ω); use \
         integrator exponential or a plant step below {:.4} ms",
        plant_step_s * 1e3, limit_s * 1e3, inductance_h * 1e3, limit_s * 1e3
    )]
    UnstablePlantStep {
        /// The integrator.
        integrator: Integrator,
        /// The plant step, s.
        plant_step_s: f64,
        /// The limit, s.
        limit_s: f64,
        /// The limit in units of L/R.
        limit_factor: f64,
        /// L, H.
        inductance_h: f64,
        /// R, Ω.
        resistance_ohm: f64,
    },
    /// The initial pose or rate contains NaN or infinity.
    #[error("the initial pose and pose rate must be finite")]
    NonFiniteInitialState,
    /// A leg is outside its stroke at the initial pose.
    #[error("initial pose: {0}")]
    InitialPoseOutsideStroke(StrokeViolation),
    /// [`Plant::set_params`](super::Plant::set_params) was given another geometry or stroke.
    #[error("the geometry and the leg stroke cannot change during a run (set_params)")]
    GeometryChangedMidRun,
    /// The Jacobian or the mass matrix is singular at the pose.
    #[error("the pose {pose:?} is singular (Jacobian or mass matrix); choose another pose")]
    SingularPose {
        /// The pose.
        pose: [f64; 6],
    },
    /// A screw friction level is out of range.
    #[error(transparent)]
    InvalidScrewFriction(#[from] ScrewFrictionError),
    /// Screw friction was asked of an integrator other than `exponential`.
    #[error(
        "screw friction is modelled for the exponential integrator only (it solves the stick \
         state in the step's implicit velocity), not {integrator}; use integrator exponential"
    )]
    ScrewFrictionNeedsExponential {
        /// The integrator asked for.
        integrator: Integrator,
    },
    /// A driver setting is out of range.
    #[error(transparent)]
    InvalidDriver(#[from] DriverError),
    /// A driver current limit was asked of an integrator other than `exponential`.
    #[error(
        "the driver current limit is modelled for the exponential integrator only (it holds \
         the end-of-step current of eq. 8's closed form at the limit), not {integrator}; use \
         integrator exponential"
    )]
    CurrentLimitNeedsExponential {
        /// The integrator asked for.
        integrator: Integrator,
    },
    /// A backlash width is out of range.
    #[error(transparent)]
    InvalidBacklash(#[from] BacklashError),
    /// Backlash was asked of an integrator other than `exponential`.
    #[error(
        "backlash is modelled for the exponential integrator only (it solves the contact \
         state in the step's implicit velocity), not {integrator}; use integrator exponential"
    )]
    BacklashNeedsExponential {
        /// The integrator asked for.
        integrator: Integrator,
    },
}
