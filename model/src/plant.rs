//! The plant: state, zero-order-hold stepping with a chosen integrator, outputs, energy ledger,
//! divergence detection, and the closed-form hold voltages.

use serde::{Deserialize, Serialize};

use crate::backlash::{Backlash, BacklashError, BacklashSensor};
use crate::driver::{Driver, DriverError};
use crate::dynamics::{ActuatorConstants, DynamicsTerms, Model};
use crate::friction::{solve_friction, ScrewFriction, ScrewFrictionError};
use crate::integrator::Integrator;
use crate::kinematics::{check_stroke, inverse_kinematics, StrokeViolation};
use crate::linalg::{
    lu_singular6, lu_solve6_transposed, mat6_t_vec, mat6_vec, Ldlt6, SingularMatrix,
};
use crate::params::{ParamError, Params};

/// The integrated state of the plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Simulation time, s.
    pub t_s: f64,
    /// `X = [x, y, z, roll, pitch, yaw]`, m and rad.
    pub pose: [f64; 6],
    /// `Ẋ`, m/s and rad/s (Euler-angle rates, not angular velocity).
    pub pose_rate: [f64; 6],
    /// Motor currents, A.
    pub current_a: [f64; 6],
}

/// What the plant shows the outside world after a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlantOutputs {
    /// Simulation time, s.
    pub t_s: f64,
    /// `X`, m and rad.
    pub pose: [f64; 6],
    /// `Ẋ`, m/s and rad/s.
    pub pose_rate: [f64; 6],
    /// Leg lengths (eq. 7), m.
    pub leg_length_m: [f64; 6],
    /// Leg rates `L̇ = JẊ` (eq. 5), m/s.
    pub leg_rate_m_s: [f64; 6],
    /// Leg lengths as incremental encoders report them (quantised to `lead/(n·counts)`), m.
    pub measured_leg_length_m: [f64; 6],
    /// Motor currents, A.
    pub current_a: [f64; 6],
    /// Actuator forces along the legs (eq. 14), N; positive extends.
    pub actuator_force_n: [f64; 6],
}

/// Energies stored in the plant now, and energies that flowed in or were lost since t = 0.
/// Flows are integrated with the integrator's own quadrature.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyLedger {
    /// `½ẊᵀMẊ + ½(M_a/K_a)·ΣL̇²`: platform, legs and the reflected rotor/screw inertia, J.
    pub kinetic_j: f64,
    /// Gravitational potential energy (zero at the base plane), J.
    pub potential_j: f64,
    /// `½L·ΣI²`, J.
    pub magnetic_j: f64,
    /// `∫ΣV·I dt`, J.
    pub electrical_in_j: f64,
    /// `∫R·ΣI² dt`, J.
    pub copper_loss_j: f64,
    /// `∫(N_a/K_a)·ΣL̇² dt`, J.
    pub friction_loss_j: f64,
    /// `∫(K_b − K_t)·Σθ̇_m·I dt`, J: energy the model books as lost because the datasheet K_b and
    /// K_t differ (0.26 % for the RE 25). Zero when K_b = K_t.
    pub emf_mismatch_j: f64,
    /// `∫−Σλ_i·L̇_i dt`, J: dissipated by the screw–nut dry friction ([`ScrewFriction`]).
    pub dry_friction_loss_j: f64,
    /// `Σ½·m_eff·(L̇ − u)²` over the engagements, J: lost in the inelastic impacts that close a
    /// [`Backlash`] dead band.
    pub backlash_impact_loss_j: f64,
    /// `kinetic + potential + magnetic` at t = 0, J.
    pub stored_at_start_j: f64,
}

impl EnergyLedger {
    /// `kinetic + potential + magnetic`, J.
    pub fn stored_j(&self) -> f64 {
        self.kinetic_j + self.potential_j + self.magnetic_j
    }

    /// `electrical_in − Δstored − copper − friction − emf_mismatch − dry_friction −
    /// backlash_impact`: zero for an exact integration, J.
    pub fn balance_residual_j(&self) -> f64 {
        self.electrical_in_j
            - (self.stored_j() - self.stored_at_start_j)
            - self.copper_loss_j
            - self.friction_loss_j
            - self.emf_mismatch_j
            - self.dry_friction_loss_j
            - self.backlash_impact_loss_j
    }
}

/// How the motor terminals are connected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotorCircuit {
    /// Driven by the commanded voltages through an H-bridge (clipped to ±supply).
    #[default]
    Driven,
    /// Terminals open: no current path, the current stays zero and voltages are ignored.
    /// With zero friction this is the lossless free motion of the mechanism.
    OpenCircuit,
}

/// Options of [`Plant::with_options`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantOptions {
    /// Motor terminals driven or open.
    pub motor_circuit: MotorCircuit,
    /// Skip the up-front check that the plant step is below the integrator's stability limit
    /// (used to demonstrate the instability).
    pub allow_unstable_step: bool,
    /// Dry friction with stiction in each leg's screw–nut contact (default: none). Needs the
    /// `exponential` integrator.
    pub screw_friction: ScrewFriction,
    /// The H-bridge's PWM resolution and current limit (default: ideal). The current limit
    /// needs the `exponential` integrator; it works together with `screw_friction`.
    pub driver: Driver,
    /// A dead band in each leg's screw–nut contact (default: none). Needs the `exponential`
    /// integrator; it works together with `screw_friction` (on the motor side of the band)
    /// and `driver`.
    pub backlash: Backlash,
}

/// Why the integration was stopped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum DivergenceReason {
    /// A state variable became NaN or infinite.
    NonFiniteState,
    /// A motor current beyond ten times the stall current at the supply voltage.
    CurrentBeyondBound {
        /// Leg index.
        leg: usize,
        /// Current, A.
        current_a: f64,
        /// Bound, A.
        bound_a: f64,
    },
    /// A platform speed beyond a physically absurd bound.
    LinearSpeedBeyondBound {
        /// |velocity component|, m/s.
        speed_m_s: f64,
        /// Bound, m/s.
        bound_m_s: f64,
    },
    /// An Euler-angle rate beyond a physically absurd bound.
    AngularRateBeyondBound {
        /// |rate|, rad/s.
        rate_rad_s: f64,
        /// Bound, rad/s.
        bound_rad_s: f64,
    },
    /// A leg far outside its stroke (one stroke span beyond either end).
    LegOutsideEnvelope {
        /// Leg index.
        leg: usize,
        /// Length, m.
        length_m: f64,
        /// Envelope minimum, m.
        min_m: f64,
        /// Envelope maximum, m.
        max_m: f64,
    },
    /// A platform joint at or below the base joint plane (the platform went through the base).
    JointBelowBase {
        /// Leg index.
        leg: usize,
    },
    /// `M + (M_a/K_a)JᵀJ` is not positive definite (e.g. pitch at ±90°).
    SingularMassMatrix,
    /// The Jacobian is singular: the legs cannot hold the platform.
    SingularJacobian,
}

impl std::fmt::Display for DivergenceReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DivergenceReason::NonFiniteState => write!(f, "the state became NaN or infinite"),
            DivergenceReason::CurrentBeyondBound {
                leg,
                current_a,
                bound_a,
            } => write!(
                f,
                "the current of leg {} reached {current_a:.3e} A (bound {bound_a:.1} A)",
                leg + 1
            ),
            DivergenceReason::LinearSpeedBeyondBound {
                speed_m_s,
                bound_m_s,
            } => write!(
                f,
                "the platform speed reached {speed_m_s:.3e} m/s (bound {bound_m_s} m/s)"
            ),
            DivergenceReason::AngularRateBeyondBound {
                rate_rad_s,
                bound_rad_s,
            } => write!(
                f,
                "an Euler-angle rate reached {rate_rad_s:.3e} rad/s (bound {bound_rad_s} rad/s)"
            ),
            DivergenceReason::LegOutsideEnvelope {
                leg,
                length_m,
                min_m,
                max_m,
            } => write!(
                f,
                "leg {} reached {length_m:.4} m, outside the envelope [{min_m:.4}, {max_m:.4}] m",
                leg + 1
            ),
            DivergenceReason::JointBelowBase { leg } => write!(
                f,
                "the platform joint of leg {} reached the base joint plane",
                leg + 1
            ),
            DivergenceReason::SingularMassMatrix => {
                write!(f, "the mass matrix became singular (pitch near ±90°?)")
            }
            DivergenceReason::SingularJacobian => {
                write!(f, "the Jacobian became singular (a kinematic singularity)")
            }
        }
    }
}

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
    /// [`Plant::set_params`] was given another geometry or stroke.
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

/// Bound on |current|: ten times the stall current at the supply voltage.
const CURRENT_BOUND_STALL_MULTIPLE: f64 = 10.0;
/// Bound on |ẋ|, |ẏ|, |ż|, m/s.
const LINEAR_SPEED_BOUND_M_S: f64 = 100.0;
/// Bound on the Euler-angle rates, rad/s.
const ANGULAR_RATE_BOUND_RAD_S: f64 = 1000.0;
/// Tolerance on "period is an integer multiple of the plant step", relative.
const PERIOD_MULTIPLE_TOLERANCE: f64 = 1e-9;

/// Everything integrated: mechanics, currents, the energy flows
/// `[electrical in, copper, friction, emf mismatch, dry friction]`, and the screw friction
/// forces of the last plant step (N; they start the next step's friction solve).
#[derive(Debug, Clone, Copy, PartialEq)]
struct FullState {
    pose: [f64; 6],
    rate: [f64; 6],
    current: [f64; 6],
    energy: [f64; 5],
    friction_force_n: [f64; 6],
    /// The driver's current limit of the last plant step: the voltage applied (V) and whether
    /// each leg was limited (zero and false without a current limit).
    limited: LimitedVoltage,
    /// The backlash contacts (zero without [`Backlash`]).
    backlash: BacklashState,
}

/// [`FullState`]'s backlash part.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct BacklashState {
    /// Gap `d = L − s` of each leg (leg length minus the nut position the screw sets), m,
    /// within ±b/2.
    gap_m: [f64; 6],
    /// Motor-side rate `u` along the leg, m/s (`θ̇_m = (2πn/p)·u`).
    motor_rate_m_s: [f64; 6],
    /// The end of the band each leg touches: −1 (`d = −b/2`), +1 (`d = +b/2`), 0 inside.
    side: [f64; 6],
    /// The contact force on the leg side over the last plant step, N; positive extends.
    contact_force_n: [f64; 6],
    /// The Carnot losses of the engagements so far, J.
    impact_loss_j: f64,
}

/// [`FullState`]'s driver part.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct LimitedVoltage {
    voltage_v: [f64; 6],
    limiting: [bool; 6],
}

impl FullState {
    /// `self + h·d`.
    fn add_scaled(&self, d: &FullState, h: f64) -> FullState {
        let mut out = *self;
        for i in 0..6 {
            out.pose[i] += h * d.pose[i];
            out.rate[i] += h * d.rate[i];
            out.current[i] += h * d.current[i];
        }
        for i in 0..5 {
            out.energy[i] += h * d.energy[i];
        }
        out
    }
}

/// What the exponential integrator's step keeps constant for a plant step, a model and a motor
/// circuit (computed once, not every plant step): `e^{−hR/L}`, `φ = (1 − e^{−hR/L})/(hR/L)`,
/// `τ = L/R`, and the mass each leg adds along its axis, `M_a/K_a + h·c_i`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CurrentDecay {
    decay: f64,
    phi: f64,
    time_constant_s: f64,
    leg_mass_kg: [f64; 6],
}

impl CurrentDecay {
    fn new(model: &Model, driven: bool, h: f64) -> CurrentDecay {
        // R, L and M_a/K_a are the same on every leg.
        let actuator = model.actuator();
        let exponent = h * actuator.resistance_ohm / actuator.inductance_h;
        let phi = -(-exponent).exp_m1() / exponent;
        let mut leg_mass_kg = [0.0; 6];
        for (m, a) in leg_mass_kg.iter_mut().zip(model.leg_actuators()) {
            // c_i = (1 − φ)(K_t/K_a)(K_b 2πn/p)/R + N_a/K_a (see `Plant::exponential_step`).
            let electrical_damping = if driven {
                (1.0 - phi) * a.force_per_current_n_per_a * a.back_emf_v_s_per_m / a.resistance_ohm
            } else {
                0.0
            };
            *m = a.reflected_mass_kg + h * (electrical_damping + a.reflected_damping_n_s_per_m);
        }
        CurrentDecay {
            decay: (-exponent).exp(),
            phi,
            time_constant_s: actuator.electrical_time_constant_s(),
            leg_mass_kg,
        }
    }
}

/// The simulated Stewart platform. Create with [`Plant::new`], advance with [`Plant::step`].
#[derive(Debug, Clone)]
pub struct Plant {
    model: Model,
    integrator: Integrator,
    plant_step_s: f64,
    options: PlantOptions,
    full: FullState,
    steps_taken: u64,
    state: PlantState,
    outputs: PlantOutputs,
    applied_voltage_v: [f64; 6],
    stored_at_start_j: f64,
    envelope_m: (f64, f64),
    current_bound_a: f64,
    /// `Model::terms` at the current state (a pure function of `(X, Ẋ)`): the next step's first
    /// plant step starts from it instead of evaluating it again.
    terms: DynamicsTerms,
    /// `[kinetic, potential, magnetic]` at the current state, J.
    stored_now_j: [f64; 3],
    current_decay: CurrentDecay,
    /// The last controller period `step` was given and its number of plant steps.
    last_period: (f64, u64),
    /// `exponential` only: its step's matrix `M + Jᵀ·diag(leg_mass)·J` factorised at `terms`.
    /// The matrix does not depend on the voltages, so it is factorised together with eq. 19's
    /// at the outputs, and the next step only solves with it.
    step_factor: StepFactor,
}

/// [`Plant`]'s `step_factor`: the factorisation, valid if the matrix is positive definite, and
/// the leg masses it was factorised with ([`Plant::step_leg_masses`]: the step's own, or with a
/// current limit those of the legs the last step limited).
#[derive(Debug, Clone, Copy, PartialEq)]
struct StepFactor {
    factor: Ldlt6,
    positive_definite: bool,
    leg_mass_kg: [f64; 6],
}

impl StepFactor {
    fn result(&self) -> Result<&Ldlt6, SingularMatrix> {
        if self.positive_definite {
            Ok(&self.factor)
        } else {
            Err(SingularMatrix)
        }
    }
}

impl Plant {
    /// A plant at `initial_pose` moving at `initial_pose_rate`, with zero current. Validates the
    /// parameters, the plant step (for `euler` and `rk4` against their stability limit), and that
    /// every leg is within its stroke at the initial pose.
    pub fn new(
        params: &Params,
        integrator: Integrator,
        plant_step_s: f64,
        initial_pose: [f64; 6],
        initial_pose_rate: [f64; 6],
    ) -> Result<Plant, ModelError> {
        Plant::with_options(
            params,
            integrator,
            plant_step_s,
            initial_pose,
            initial_pose_rate,
            PlantOptions::default(),
        )
    }

    /// [`Plant::new`] with options (open-circuit motors, skipping the stability check).
    pub fn with_options(
        params: &Params,
        integrator: Integrator,
        plant_step_s: f64,
        initial_pose: [f64; 6],
        initial_pose_rate: [f64; 6],
        options: PlantOptions,
    ) -> Result<Plant, ModelError> {
        let model = Model::new(params)?;
        if !(plant_step_s.is_finite() && plant_step_s > 0.0) {
            return Err(ModelError::InvalidPlantStep { plant_step_s });
        }
        let actuator = *model.actuator();
        // The limit comes from the electrical pole −R/L, which open-circuit motors do not have.
        let electrical_pole = options.motor_circuit == MotorCircuit::Driven;
        if let (true, Some(limit_factor)) = (
            electrical_pole,
            integrator.stability_limit_in_time_constants(),
        ) {
            let limit_s = limit_factor * actuator.electrical_time_constant_s();
            if plant_step_s > limit_s && !options.allow_unstable_step {
                return Err(ModelError::UnstablePlantStep {
                    integrator,
                    plant_step_s,
                    limit_s,
                    limit_factor,
                    inductance_h: actuator.inductance_h,
                    resistance_ohm: actuator.resistance_ohm,
                });
            }
        }
        if initial_pose
            .iter()
            .chain(initial_pose_rate.iter())
            .any(|v| !v.is_finite())
        {
            return Err(ModelError::NonFiniteInitialState);
        }
        let legs = inverse_kinematics(model.geometry(), &initial_pose);
        check_stroke(params, &legs.length_m).map_err(ModelError::InitialPoseOutsideStroke)?;
        let span = params.leg.stroke_max_m - params.leg.stroke_min_m;
        let envelope_m = (
            (params.leg.stroke_min_m - span).max(0.25 * params.leg.stroke_min_m),
            params.leg.stroke_max_m + span,
        );
        options.screw_friction.validate()?;
        if options.screw_friction.is_on() && integrator != Integrator::Exponential {
            return Err(ModelError::ScrewFrictionNeedsExponential { integrator });
        }
        options.driver.validate()?;
        if options.driver.limits_current() && integrator != Integrator::Exponential {
            return Err(ModelError::CurrentLimitNeedsExponential { integrator });
        }
        options.backlash.validate()?;
        if options.backlash.is_on() && integrator != Integrator::Exponential {
            return Err(ModelError::BacklashNeedsExponential { integrator });
        }
        let mut full = FullState {
            pose: initial_pose,
            rate: initial_pose_rate,
            current: [0.0; 6],
            energy: [0.0; 5],
            friction_force_n: [0.0; 6],
            limited: LimitedVoltage::default(),
            backlash: BacklashState::default(),
        };
        let state = PlantState {
            t_s: 0.0,
            pose: initial_pose,
            pose_rate: initial_pose_rate,
            current_a: [0.0; 6],
        };
        let terms = model.terms(&full.pose, &full.rate);
        if options.backlash.is_on() {
            // Every nut starts on its lower flank (the legs carry the platform in compression),
            // the motor turning with its leg.
            full.backlash.motor_rate_m_s = terms.leg_rate_m_s;
            for i in 0..6 {
                full.backlash.gap_m[i] = -0.5 * options.backlash.width_m[i];
                full.backlash.side[i] = -1.0;
            }
        }
        let current_decay = CurrentDecay::new(&model, electrical_pole, plant_step_s);
        let mut plant = Plant {
            current_bound_a: CURRENT_BOUND_STALL_MULTIPLE * params.drive.supply_voltage_v
                / params.motor.resistance_ohm,
            model,
            integrator,
            plant_step_s,
            options,
            full,
            steps_taken: 0,
            outputs: PlantOutputs {
                t_s: 0.0,
                pose: initial_pose,
                pose_rate: initial_pose_rate,
                leg_length_m: legs.length_m,
                leg_rate_m_s: [0.0; 6],
                measured_leg_length_m: [0.0; 6],
                current_a: [0.0; 6],
                actuator_force_n: [0.0; 6],
            },
            state,
            applied_voltage_v: [0.0; 6],
            stored_at_start_j: 0.0,
            envelope_m,
            terms,
            stored_now_j: [0.0; 3],
            current_decay,
            last_period: (f64::NAN, 0),
            step_factor: StepFactor {
                factor: Ldlt6::ZERO,
                positive_definite: false,
                leg_mass_kg: [0.0; 6],
            },
        };
        (plant.outputs, plant.stored_now_j, plant.step_factor) = plant
            .evaluate_outputs(&full, &plant.terms, 0.0)
            .map_err(|_| ModelError::SingularPose { pose: initial_pose })?;
        plant.stored_at_start_j = plant.energy().stored_j();
        Ok(plant)
    }

    /// Hold `voltages_v` (clipped to ±supply) for `period_s` (zero-order hold), advancing by
    /// `round(period_s/h)` plant steps. The period must be an integer multiple of the plant step
    /// (within 1e-9 relative). A step is all-or-nothing: on any error the plant is unchanged and
    /// a `Diverged` error carries the offending state.
    pub fn step(&mut self, voltages_v: &[f64; 6], period_s: f64) -> Result<(), PlantError> {
        for (leg, &value_v) in voltages_v.iter().enumerate() {
            if !value_v.is_finite() {
                return Err(PlantError::NonFiniteVoltage { leg, value_v });
            }
        }
        let substeps = self.substeps(period_s)?;
        let supply = self.model.params().drive.supply_voltage_v;
        let mut applied = [0.0; 6];
        for (a, v) in applied.iter_mut().zip(voltages_v.iter()) {
            *a = v.clamp(-supply, supply);
        }
        if self.options.driver.quantises() {
            for (leg, a) in applied.iter_mut().enumerate() {
                *a = self.options.driver.pwm_voltage_v(leg, *a, supply);
            }
        }
        if self.options.driver.has_dead_time() {
            for (leg, a) in applied.iter_mut().enumerate() {
                let current = self.full.current[leg];
                let loss = self.options.driver.dead_time_loss_v(leg, supply);
                if a.abs() <= loss {
                    *a = 0.0;
                } else if current != 0.0 {
                    *a = (*a - loss.copysign(current)).clamp(-supply, supply);
                }
            }
        }
        let h = self.plant_step_s;
        match self.integrate(&applied, substeps, h) {
            Ok(()) => {
                self.applied_voltage_v = if self.options.driver.limits_current() {
                    self.full.limited.voltage_v
                } else {
                    applied
                };
                Ok(())
            }
            Err(error) => {
                // `integrate` advanced the cached terms (and may have factorised the next step's
                // matrix); the state itself is unchanged.
                self.model
                    .terms_into(&self.full.pose, &self.full.rate, &mut self.terms);
                if self.integrator == Integrator::Exponential {
                    let leg_mass_kg = self.step_leg_masses(&self.full.limited.limiting);
                    let [positive_definite] = self.model.factor_loaded_mass(
                        &self.terms,
                        [&leg_mass_kg],
                        [&mut self.step_factor.factor],
                    );
                    self.step_factor.positive_definite = positive_definite;
                    self.step_factor.leg_mass_kg = leg_mass_kg;
                }
                Err(error)
            }
        }
    }

    /// `substeps` plant steps under `applied` volts, then the outputs; the state, outputs and
    /// energies are replaced only if every step and the outputs succeed. `self.terms` always
    /// ends at the last state reached.
    fn integrate(&mut self, applied: &[f64; 6], substeps: u64, h: f64) -> Result<(), PlantError> {
        let mut full = self.full;
        let mut steps = self.steps_taken;
        for substep in 0..substeps {
            let terms = &self.terms;
            let result = match self.integrator {
                Integrator::Euler => self.euler_step(&full, terms, applied, h),
                Integrator::Rk4 => self.rk4_step(&full, terms, applied, h),
                // The first plant step starts from the state the outputs were shown for: its
                // envelope is checked and its matrix factorised (`output_dynamics`).
                Integrator::Exponential => {
                    let start = (substep == 0).then_some(&self.step_factor);
                    self.exponential_step(&full, terms, applied, h, start)
                }
            };
            let next = result.map_err(|reason| self.diverged(reason, &full, steps as f64 * h))?;
            steps += 1;
            self.check_state(&next)
                .map_err(|reason| self.diverged(reason, &next, steps as f64 * h))?;
            // Needed by the next plant step or, after the last one, by the outputs; a stuck
            // platform's `(X, Ẋ)` is bit for bit the last one, whose terms these are.
            let unchanged = same_bits(&next.pose, &full.pose) && same_bits(&next.rate, &full.rate);
            full = next;
            if !unchanged {
                self.model
                    .terms_into(&full.pose, &full.rate, &mut self.terms);
            }
        }
        let t_s = steps as f64 * h;
        // Written in place; `step` factorises it again at the old state if this fails.
        let step_leg_mass_kg = self.step_leg_masses(&full.limited.limiting);
        let context = OutputContext {
            model: &self.model,
            integrator: self.integrator,
            envelope_m: self.envelope_m,
            step_leg_mass_kg: &step_leg_mass_kg,
        };
        let dynamics = context
            .output_dynamics(&full, &self.terms, &mut self.step_factor)
            .map_err(|reason| self.diverged(reason, &full, t_s))?;
        write_outputs(
            (&self.model, &self.options.backlash),
            &full,
            &self.terms,
            (&dynamics.0, &dynamics.1),
            t_s,
            &mut self.outputs,
            &mut self.stored_now_j,
        );
        self.full = full;
        self.steps_taken = steps;
        self.state = PlantState {
            t_s,
            pose: full.pose,
            pose_rate: full.rate,
            current_a: full.current,
        };
        Ok(())
    }

    /// Replaces the parameter set mid-run (a payload put on the platform, a sagging supply, a
    /// worn motor), keeping the state `(X, Ẋ, I)` and the time. The geometry and the stroke must
    /// not change (the state is only meaningful for the same legs). The energy ledger stays
    /// balanced: the stored energy the change adds (e.g. `Δm·g·z` for a payload) is booked
    /// as if it had been there at the start.
    pub fn set_params(&mut self, params: &Params) -> Result<(), ModelError> {
        let old = self.model.params();
        if params.geometry != old.geometry
            || params.leg.stroke_min_m != old.leg.stroke_min_m
            || params.leg.stroke_max_m != old.leg.stroke_max_m
        {
            return Err(ModelError::GeometryChangedMidRun);
        }
        let stored_before_j = self.energy().stored_j();
        let previous = std::mem::replace(&mut self.model, Model::new(params)?);
        let decay = CurrentDecay::new(&self.model, self.driven(), self.plant_step_s);
        let previous_decay = std::mem::replace(&mut self.current_decay, decay);
        let terms = self.model.terms(&self.full.pose, &self.full.rate);
        match self.evaluate_outputs(&self.full, &terms, self.state.t_s) {
            Ok((outputs, stored_now_j, step_factor)) => {
                self.outputs = outputs;
                self.stored_now_j = stored_now_j;
                self.terms = terms;
                self.step_factor = step_factor;
            }
            Err(_) => {
                self.model = previous;
                self.current_decay = previous_decay;
                return Err(ModelError::SingularPose {
                    pose: self.full.pose,
                });
            }
        }
        self.current_bound_a = CURRENT_BOUND_STALL_MULTIPLE * params.drive.supply_voltage_v
            / params.motor.resistance_ohm;
        self.stored_at_start_j += self.energy().stored_j() - stored_before_j;
        Ok(())
    }

    /// The state after the last step.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Outputs at the current state (computed at the end of the last step).
    pub fn outputs(&self) -> PlantOutputs {
        self.outputs.clone()
    }

    /// The energy ledger at the current state (stored energies computed at the end of the last
    /// step, flows integrated since t = 0).
    pub fn energy(&self) -> EnergyLedger {
        let s = &self.full;
        let [kinetic_j, potential_j, magnetic_j] = self.stored_now_j;
        EnergyLedger {
            kinetic_j,
            potential_j,
            magnetic_j,
            electrical_in_j: s.energy[0],
            copper_loss_j: s.energy[1],
            friction_loss_j: s.energy[2],
            emf_mismatch_j: s.energy[3],
            dry_friction_loss_j: s.energy[4],
            backlash_impact_loss_j: s.backlash.impact_loss_j,
            stored_at_start_j: self.stored_at_start_j,
        }
    }

    /// The parameter set.
    pub fn params(&self) -> &Params {
        self.model.params()
    }

    /// The model (geometry, actuator constants, M, V, G, J).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The integrator.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// The plant step h, s.
    pub fn plant_step_s(&self) -> f64 {
        self.plant_step_s
    }

    /// The screw friction force of each leg over the last plant step (zero without
    /// [`ScrewFriction`]), N along the leg; positive extends.
    pub fn screw_friction_force_n(&self) -> [f64; 6] {
        self.full.friction_force_n
    }

    /// The voltages applied during the last plant step (commanded, clipped to ±supply, on the
    /// PWM grid of [`Driver`], reduced by its current limit), V.
    pub fn applied_voltages_v(&self) -> [f64; 6] {
        self.applied_voltage_v
    }

    /// The [`Backlash`] gap `d = L − s` of each leg (leg length minus the nut position the
    /// screw sets; within ±b/2, −b/2 at the start), m; zero without backlash.
    pub fn backlash_gap_m(&self) -> [f64; 6] {
        self.full.backlash.gap_m
    }

    /// The [`Backlash`] motor-side rate `u` of each leg along the leg (`θ̇_m = (2πn/p)·u`, what
    /// the back-EMF sees), m/s; zero without backlash.
    pub fn backlash_motor_rate_m_s(&self) -> [f64; 6] {
        self.full.backlash.motor_rate_m_s
    }

    /// Whether [`Driver`]'s current limit held each leg's current in the last plant step.
    pub fn current_limiting(&self) -> [bool; 6] {
        self.full.limited.limiting
    }

    /// [`Plant::substeps_of`], remembered for the last period (a run keeps one period).
    fn substeps(&mut self, period_s: f64) -> Result<u64, PlantError> {
        if period_s == self.last_period.0 {
            return Ok(self.last_period.1);
        }
        let count = self.substeps_of(period_s)?;
        self.last_period = (period_s, count);
        Ok(count)
    }

    fn substeps_of(&self, period_s: f64) -> Result<u64, PlantError> {
        let err = PlantError::PeriodNotMultipleOfStep {
            period_s,
            plant_step_s: self.plant_step_s,
        };
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(err);
        }
        let count = (period_s / self.plant_step_s).round();
        if count < 1.0
            || (count * self.plant_step_s - period_s).abs() > PERIOD_MULTIPLE_TOLERANCE * period_s
        {
            return Err(err);
        }
        Ok(count as u64)
    }

    fn driven(&self) -> bool {
        self.options.motor_circuit == MotorCircuit::Driven
    }

    fn check_state(&self, s: &FullState) -> Result<(), DivergenceReason> {
        let finite = |values: &[f64]| values.iter().all(|v| v.is_finite());
        if !(finite(&s.pose) && finite(&s.rate) && finite(&s.current) && finite(&s.energy)) {
            return Err(DivergenceReason::NonFiniteState);
        }
        for (leg, &current_a) in s.current.iter().enumerate() {
            if current_a.abs() > self.current_bound_a {
                return Err(DivergenceReason::CurrentBeyondBound {
                    leg,
                    current_a,
                    bound_a: self.current_bound_a,
                });
            }
        }
        for &speed in &s.rate[..3] {
            if speed.abs() > LINEAR_SPEED_BOUND_M_S {
                return Err(DivergenceReason::LinearSpeedBeyondBound {
                    speed_m_s: speed.abs(),
                    bound_m_s: LINEAR_SPEED_BOUND_M_S,
                });
            }
        }
        for &rate in &s.rate[3..] {
            if rate.abs() > ANGULAR_RATE_BOUND_RAD_S {
                return Err(DivergenceReason::AngularRateBeyondBound {
                    rate_rad_s: rate.abs(),
                    bound_rad_s: ANGULAR_RATE_BOUND_RAD_S,
                });
            }
        }
        Ok(())
    }

    fn diverged(&self, reason: DivergenceReason, s: &FullState, t_s: f64) -> PlantError {
        let tau_s = self.model.actuator().electrical_time_constant_s();
        let h = self.plant_step_s;
        let integrator_advice = match self.integrator.stability_limit_in_time_constants() {
            Some(factor) => {
                let limit = if factor == 2.0 {
                    "2L/R".to_string()
                } else {
                    format!("{factor}·L/R")
                };
                format!(
                    "{} is stable only for h < {limit} = {:.3} ms; use exponential or a smaller \
                     plant_step",
                    self.integrator,
                    factor * tau_s * 1e3
                )
            }
            None => "exponential is stable at large steps, so check the commanded voltages and \
                     the controller; a smaller plant_step resolves fast motion better"
                .to_string(),
        };
        let advice = match reason {
            DivergenceReason::LegOutsideEnvelope { .. }
            | DivergenceReason::JointBelowBase { .. }
            | DivergenceReason::SingularMassMatrix
            | DivergenceReason::SingularJacobian => format!(
                "the platform left its workspace or reached a singular pose; check the commanded \
                 voltages and the controller (if the motion is not physical: {integrator_advice})"
            ),
            _ => integrator_advice,
        };
        PlantError::Diverged {
            t_s,
            state: Box::new(PlantState {
                t_s,
                pose: s.pose,
                pose_rate: s.rate,
                current_a: s.current,
            }),
            reason,
            integrator: self.integrator,
            plant_step_s: h,
            advice,
        }
    }

    /// Time derivative of the full state (eqs. 2, 5, 10, 14, 19) and the power flows.
    /// Returns the derivative and the leg rates `L̇ = JẊ`.
    /// `terms` must be `Model::terms` at `s`.
    fn derivative(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        voltage_v: &[f64; 6],
    ) -> Result<(FullState, [f64; 6]), DivergenceReason> {
        check_envelope(self.envelope_m, terms)?;
        let acceleration = self
            .model
            .pose_acceleration(terms, &s.current)
            .map_err(|_| DivergenceReason::SingularMassMatrix)?;
        let flows = self.power_flows(voltage_v, &s.current, &terms.leg_rate_m_s);
        let mut d = FullState {
            pose: s.rate,
            rate: acceleration,
            current: [0.0; 6],
            energy: [flows[0], flows[1], flows[2], flows[3], 0.0],
            friction_force_n: [0.0; 6],
            limited: LimitedVoltage::default(),
            backlash: BacklashState::default(),
        };
        if self.driven() {
            for i in 0..6 {
                d.current[i] = self.model.current_rate_a_s(
                    i,
                    voltage_v[i],
                    s.current[i],
                    terms.leg_rate_m_s[i],
                );
            }
        }
        Ok((d, terms.leg_rate_m_s))
    }

    /// `[ΣV·I, R·ΣI², Σ(N_a/K_a)_i·L̇_i², Σ(K_b − K_t)_i·(2πn/p)·L̇_i·I_i]`, W (each leg with
    /// its own motor constants).
    fn power_flows(
        &self,
        voltage_v: &[f64; 6],
        current_a: &[f64; 6],
        leg_rate_m_s: &[f64; 6],
    ) -> [f64; 4] {
        let mut p = [0.0; 4];
        for (i, a) in self.model.leg_actuators().iter().enumerate() {
            if self.driven() {
                p[0] += voltage_v[i] * current_a[i];
                p[1] += a.resistance_ohm * current_a[i] * current_a[i];
                p[3] += a.emf_mismatch_v_s_per_m * leg_rate_m_s[i] * current_a[i];
            }
            p[2] += a.reflected_damping_n_s_per_m * leg_rate_m_s[i] * leg_rate_m_s[i];
        }
        p
    }

    /// The paper's discrete model, eqs. (16)–(20).
    fn euler_step(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        voltage_v: &[f64; 6],
        h: f64,
    ) -> Result<FullState, DivergenceReason> {
        let (d, leg_rate) = self.derivative(s, terms, voltage_v)?;
        // Eqs. (16), (17) and the energy flows: forward Euler.
        let mut next = s.add_scaled(&d, h);
        // Eq. (18): I_{k+1} = (T/L)V_k + ((L − TR)/L)I_k − (T·K_b·2πn/(L p))·L̇_k, L̇_k = J_kẊ_k (20).
        if self.driven() {
            for (i, a) in self.model.leg_actuators().iter().enumerate() {
                let l = a.inductance_h;
                next.current[i] = h / l * voltage_v[i]
                    + (l - h * a.resistance_ohm) / l * s.current[i]
                    - h * a.back_emf_v_s_per_m / l * leg_rate[i];
            }
        }
        Ok(next)
    }

    /// Classical RK4 on the full state, with the voltages held over the step.
    fn rk4_step(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        voltage_v: &[f64; 6],
        h: f64,
    ) -> Result<FullState, DivergenceReason> {
        let stage = |state: &FullState| {
            let stage_terms = self.model.terms(&state.pose, &state.rate);
            self.derivative(state, &stage_terms, voltage_v)
        };
        let (k1, _) = self.derivative(s, terms, voltage_v)?;
        let (k2, _) = stage(&s.add_scaled(&k1, 0.5 * h))?;
        let (k3, _) = stage(&s.add_scaled(&k2, 0.5 * h))?;
        let (k4, _) = stage(&s.add_scaled(&k3, h))?;
        let mut next = *s;
        next = next.add_scaled(&k1, h / 6.0);
        next = next.add_scaled(&k2, h / 3.0);
        next = next.add_scaled(&k3, h / 3.0);
        next = next.add_scaled(&k4, h / 6.0);
        Ok(next)
    }

    /// Exponential integrator: the current exact over the step for a constant back-EMF, the
    /// mechanics by semi-implicit Euler. The back-EMF is taken at the end-of-step leg rate
    /// `L̇⁺ = J·Ẋ⁺`, which makes the electrical damping implicit (linear in Ẍ, folded into the
    /// SPD solve) and the scheme stable for `h ≫ L/R`. With `a = hR/L`, `φ = (1 − e^{−a})/a`,
    /// `I_ss = (V − K_b(2πn/p)L̇⁺)/R`:
    /// `Ī = I_ss + φ(I − I_ss)` (mean current over the step),
    /// `(M + Jᵀ·diag(M_a/K_a + h·c_i)·J)Ẍ = Jᵀ(K_t/K_a·Ī|_{L̇⁺→JẊ} − (M_a/K_a)J̇Ẋ − (N_a/K_a)JẊ) − VẊ − G`
    /// with `c_i = (1 − φ)(K_t/K_a)(K_b 2πn/p)/R + N_a/K_a` of leg i's motor; then
    /// `Ẋ⁺ = Ẋ + hẌ`, `X⁺ = X + hẊ⁺`, `I⁺ = I_ss + (I − I_ss)e^{−a}`.
    /// `start`: `s` is the state the outputs were shown for, whose envelope is checked, with
    /// the step's matrix factorised there ([`Plant::output_dynamics`]).
    fn exponential_step(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        voltage_v: &[f64; 6],
        h: f64,
        start: Option<&StepFactor>,
    ) -> Result<FullState, DivergenceReason> {
        let legs = self.model.leg_actuators();
        // R is the same on every leg.
        let resistance_ohm = self.model.actuator().resistance_ohm;
        if start.is_none() {
            check_envelope(self.envelope_m, terms)?;
        }
        let CurrentDecay {
            decay,
            phi,
            time_constant_s: tau,
            leg_mass_kg: leg_mass,
        } = self.current_decay;
        let driven = self.driven();
        let mut leg_force = [0.0; 6];
        for (i, a) in legs.iter().enumerate() {
            let k = a.force_per_current_n_per_a;
            let electrical = if driven {
                k * ((1.0 - phi) * (voltage_v[i] - a.back_emf_v_s_per_m * terms.leg_rate_m_s[i])
                    / a.resistance_ohm
                    + phi * s.current[i])
            } else {
                0.0
            };
            leg_force[i] = electrical
                - a.reflected_mass_kg * terms.jacobian_dot_times_rate[i]
                - a.reflected_damping_n_s_per_m * terms.leg_rate_m_s[i];
        }
        let mut next = *s;
        let leg_rate_next;
        let mut limited_steady = [0.0; 6];
        if driven && self.options.driver.limits_current() {
            let step = self.rate_with_current_limit(s, terms, &leg_force, voltage_v, h, start)?;
            (next.rate, leg_rate_next, next.limited) = (step.rate, step.leg_rate, step.limited);
            limited_steady = step.steady_a;
            (next.friction_force_n, next.backlash) = (step.friction_force_n, step.contacts);
        } else if self.options.backlash.is_on() {
            let drive = self.backlash_drive(s, voltage_v);
            let step = self.rate_with_backlash(s, terms, &drive, h, start, &mut None)?;
            (next.rate, leg_rate_next) = (step.rate, step.leg_rate);
            (next.backlash, next.friction_force_n) = (step.contacts, step.friction_force_n);
        } else if self.options.screw_friction.is_on() {
            let step =
                self.rate_with_friction(s, terms, (&leg_force, &leg_mass), h, start, &mut None)?;
            (next.rate, leg_rate_next, next.friction_force_n) =
                (step.rate, step.leg_rate, step.force_n);
        } else {
            let acceleration = match start {
                Some(factor) => factor
                    .result()
                    .map(|factor| self.model.solve_factored(terms, factor, &leg_force)),
                None => self.model.solve_acceleration(terms, &leg_force, &leg_mass),
            }
            .map_err(|_| DivergenceReason::SingularMassMatrix)?;
            for i in 0..6 {
                next.rate[i] = s.rate[i] + h * acceleration[i];
            }
            leg_rate_next = mat6_vec(&terms.jacobian, &next.rate);
        }
        for i in 0..6 {
            next.pose[i] = s.pose[i] + h * next.rate[i];
        }
        // The back-EMF and the motor's viscous friction follow the motor side.
        let motor_rate_next = if self.options.backlash.is_on() {
            &next.backlash.motor_rate_m_s
        } else {
            &leg_rate_next
        };
        let mut mean_current = [0.0; 6];
        let mut copper_integral_a2_s = 0.0;
        let limit = &self.options.driver.current_limit_a;
        let applied = if driven && self.options.driver.limits_current() {
            next.limited.voltage_v
        } else {
            *voltage_v
        };
        for (i, a) in legs.iter().enumerate() {
            if driven {
                let limiting = next.limited.limiting[i];
                let steady = if limiting {
                    limited_steady[i]
                } else {
                    (applied[i] - a.back_emf_v_s_per_m * motor_rate_next[i]) / a.resistance_ohm
                };
                let excess = s.current[i] - steady;
                mean_current[i] = steady + phi * excess;
                next.current[i] = if limiting {
                    limit[i].copysign(steady)
                } else {
                    steady + excess * decay
                };
                // ∫(I_ss + Δe^{−t/τ})² dt over [0, h], exactly.
                copper_integral_a2_s += steady * steady * h
                    + 2.0 * steady * excess * tau * (1.0 - decay)
                    + excess * excess * 0.5 * tau * (1.0 - decay * decay);
            }
        }
        let flows = self.power_flows(&applied, &mean_current, motor_rate_next);
        next.energy[0] += h * flows[0];
        next.energy[1] += resistance_ohm * copper_integral_a2_s;
        next.energy[2] += h * flows[2];
        next.energy[3] += h * flows[3];
        if self.options.screw_friction.is_on() {
            // With backlash the friction acts on the motor side.
            next.energy[4] -= h * crate::linalg::dot6(&next.friction_force_n, motor_rate_next);
        }
        Ok(next)
    }

    /// The exponential step's end-of-step rate `Ẋ⁺` with the screw friction forces `λ` of
    /// [`ScrewFriction`], the leg rates `L̇⁺ = J·Ẋ⁺` and `λ` (`leg_force`: every other leg
    /// force of the step). The step is
    /// linear in `λ`: `Ẋ⁺ = Ẋ⁺_free + h·A⁻¹Jᵀλ` with `A = M + Jᵀ·diag(leg_mass)·J`, so
    /// `L̇⁺ = L̇⁺_free + W·λ`, `W = h·J·A⁻¹·Jᵀ`, and `λ` is the box-constrained solution of
    /// [`solve_friction`] with bounds the Stribeck levels at the start-of-step leg rates.
    /// Two cheaper cases are tried first, each exact when its condition holds: at rest with
    /// every leg stuck (`Ẋ⁺ = 0`, `λ = J⁻ᵀ(VẊ + G) − leg_force` within every static level), and
    /// every leg slipping on in its direction (`λ_i = −μ_i·sign(L̇_i)`, and `L̇⁺_i` keeps that
    /// sign). With every leg stuck, `Ẋ⁺` is set to exactly zero (J is invertible). `statics`
    /// caches `J⁻ᵀ(VẊ + G)` across calls on the same state (`None`: not solved yet).
    fn rate_with_friction(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        (leg_force, leg_mass): (&[f64; 6], &[f64; 6]),
        h: f64,
        start: Option<&StepFactor>,
        statics: &mut Option<[f64; 6]>,
    ) -> Result<FrictionStep, DivergenceReason> {
        let friction = &self.options.screw_friction;
        let leg_rate = &terms.leg_rate_m_s;
        let bound: [f64; 6] = std::array::from_fn(|i| {
            if friction.static_n[i] > 0.0 {
                friction.level_n(i, leg_rate[i])
            } else {
                0.0
            }
        });
        if let Some(held) = self.held_by_friction(s, terms, leg_force, &bound, statics)? {
            return Ok(FrictionStep::stuck(held));
        }
        let mut local = Ldlt6::ZERO;
        let factor = match start {
            Some(factor) => factor.result(),
            None => {
                let [positive_definite] =
                    self.model
                        .factor_loaded_mass(terms, [leg_mass], [&mut local]);
                if positive_definite {
                    Ok(&local)
                } else {
                    Err(SingularMatrix)
                }
            }
        }
        .map_err(|_| DivergenceReason::SingularMassMatrix)?;
        let guess: [f64; 6] = std::array::from_fn(|i| {
            if bound[i] > 0.0 && leg_rate[i] != 0.0 {
                -bound[i] * leg_rate[i].signum()
            } else {
                0.0
            }
        });
        let mut force = *leg_force;
        for i in 0..6 {
            force[i] += guess[i];
        }
        let acceleration = self.model.solve_factored(terms, factor, &force);
        let mut rate: [f64; 6] = std::array::from_fn(|i| s.rate[i] + h * acceleration[i]);
        let rate_after = mat6_vec(&terms.jacobian, &rate);
        if (0..6).all(|i| bound[i] == 0.0 || rate_after[i] * leg_rate[i] > 0.0) {
            return Ok(FrictionStep {
                rate,
                leg_rate: rate_after,
                force_n: guess,
            });
        }
        // Column j of h·A⁻¹Jᵀ is h·A⁻¹ times row j of J.
        let mut columns = [[0.0; 6]; 6];
        for j in 0..6 {
            if bound[j] > 0.0 {
                let c = factor.solve(&terms.jacobian[j]);
                for k in 0..6 {
                    columns[j][k] = h * c[k];
                }
            }
        }
        let mut w = [[0.0; 6]; 6];
        let mut v_free = rate_after;
        for i in 0..6 {
            for j in 0..6 {
                w[i][j] = crate::linalg::dot6(&terms.jacobian[i], &columns[j]);
                v_free[i] -= w[i][j] * guess[j];
            }
        }
        let (lambda, all_stuck) = solve_friction(&w, &v_free, &bound, &s.friction_force_n);
        if all_stuck {
            return Ok(FrictionStep::stuck(lambda));
        }
        for j in 0..6 {
            let change = lambda[j] - guess[j];
            for k in 0..6 {
                rate[k] += columns[j][k] * change;
            }
        }
        Ok(FrictionStep {
            rate,
            leg_rate: mat6_vec(&terms.jacobian, &rate),
            force_n: lambda,
        })
    }

    /// Outputs and `[kinetic, potential, magnetic]` energies at `s`, and the next step's
    /// factorised matrix; `terms` = `Model::terms` at `s`.
    fn evaluate_outputs(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        t_s: f64,
    ) -> Result<(PlantOutputs, [f64; 3], StepFactor), DivergenceReason> {
        let mut step_factor = self.step_factor;
        let step_leg_mass_kg = self.step_leg_masses(&s.limited.limiting);
        let context = OutputContext {
            model: &self.model,
            integrator: self.integrator,
            envelope_m: self.envelope_m,
            step_leg_mass_kg: &step_leg_mass_kg,
        };
        let (acceleration, phi) = context.output_dynamics(s, terms, &mut step_factor)?;
        let mut outputs = self.outputs.clone();
        let mut stored_j = [0.0; 3];
        write_outputs(
            (&self.model, &self.options.backlash),
            s,
            terms,
            (&acceleration, &phi),
            t_s,
            &mut outputs,
            &mut stored_j,
        );
        Ok((outputs, stored_j, step_factor))
    }
}

impl Plant {
    /// The exponential step's `Ẋ⁺` under [`Driver`]'s current limit (`leg_force` as in
    /// [`Plant::exponential_step`], for the commanded `voltage_v`). A limited leg's steady
    /// current is fixed at `I_ss = (±I_max − I₀e^{−a})/(1 − e^{−a})`, so that `I⁺ = ±I_max`:
    /// its electrical force becomes `K_t/K_a·((1 − φ)I_ss + φI₀)` and its back-EMF term leaves
    /// the step's matrix (`c_i` without `(1 − φ)(K_t/K_a)(K_b 2πn/p)/R`); its voltage is then
    /// `V = R·I_ss + K_b(2πn/p)·L̇⁺`. The limited set is found by rounds, starting from the
    /// legs the last step limited (whose matrix `start` holds, factorised at the outputs with
    /// the next step's: a step that limits the same legs as the last factorises nothing): a free leg whose
    /// `|I⁺|` would pass `I_max` is limited; a limited leg is released when its voltage would
    /// drive harder than commanded, or put on the supply rail (free, no longer exact) when the
    /// voltage it needs is beyond it. At most [`LIMIT_ROUNDS`] rounds. With [`ScrewFriction`],
    /// each round's `Ẋ⁺` is [`Plant::rate_with_friction`]'s for that round's forces and matrix
    /// (the limited legs' current is then fixed, so the friction problem is the same linear
    /// complementarity problem in the leg rates). With [`Backlash`], each round's is
    /// [`Plant::rate_with_backlash`]'s for that round's [`LegDrive`] (a limited leg's motor side
    /// driven by `(K_t/K_a)((1 − φ)I_ss + φI₀)` without back-EMF damping), and the back-EMF of
    /// the limit's tests and voltages is the motor side's, `K_b(2πn/p)·u⁺`.
    fn rate_with_current_limit(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        leg_force: &[f64; 6],
        voltage_v: &[f64; 6],
        h: f64,
        start: Option<&StepFactor>,
    ) -> Result<LimitedStep, DivergenceReason> {
        let legs = self.model.leg_actuators();
        let limit = &self.options.driver.current_limit_a;
        let supply = self.model.params().drive.supply_voltage_v;
        let CurrentDecay {
            decay,
            phi,
            leg_mass_kg,
            ..
        } = self.current_decay;
        // The search starts from the legs the last step limited (usually the answer, whose
        // matrix `start` holds then).
        let mut state: [LegLimit; 6] = std::array::from_fn(|i| {
            if s.limited.limiting[i] {
                LegLimit::Limited(s.current[i].signum())
            } else {
                LegLimit::Free
            }
        });
        let mut command = *voltage_v;
        let mut step = LimitedStep {
            rate: s.rate,
            leg_rate: terms.leg_rate_m_s,
            limited: LimitedVoltage::default(),
            steady_a: [0.0; 6],
            friction_force_n: [0.0; 6],
            contacts: s.backlash,
        };
        let backlash = self.options.backlash.is_on();
        // The stuck test's statics `J⁻ᵀ(VẊ + G)` depend on the state only: solved once.
        let mut statics = None;
        for _ in 0..LIMIT_ROUNDS {
            let mut force = *leg_force;
            let mut mass = leg_mass_kg;
            for (i, a) in legs.iter().enumerate() {
                let k = a.force_per_current_n_per_a;
                let free_steady = (voltage_v[i] - a.back_emf_v_s_per_m * terms.leg_rate_m_s[i])
                    / a.resistance_ohm;
                match state[i] {
                    LegLimit::Free => {}
                    LegLimit::Rail => {
                        force[i] +=
                            k * (1.0 - phi) * (command[i] - voltage_v[i]) / a.resistance_ohm;
                    }
                    LegLimit::Limited(sign) => {
                        let steady = (sign * limit[i] - s.current[i] * decay) / (1.0 - decay);
                        step.steady_a[i] = steady;
                        force[i] += k * (1.0 - phi) * (steady - free_steady);
                        mass[i] -= limited_mass_change_kg(a, phi, h);
                    }
                }
            }
            let start = start.filter(|f| f.leg_mass_kg == mass);
            if backlash {
                let mut drive = self.backlash_drive(s, &command);
                for (i, a) in legs.iter().enumerate() {
                    if let LegLimit::Limited(_) = state[i] {
                        drive.electrical[i] = a.force_per_current_n_per_a
                            * ((1.0 - phi) * step.steady_a[i] + phi * s.current[i]);
                        drive.damping[i] = a.reflected_damping_n_s_per_m;
                    }
                }
                drive.mass = mass;
                let contact = self.rate_with_backlash(s, terms, &drive, h, start, &mut statics)?;
                (
                    step.rate,
                    step.leg_rate,
                    step.friction_force_n,
                    step.contacts,
                ) = (
                    contact.rate,
                    contact.leg_rate,
                    contact.friction_force_n,
                    contact.contacts,
                );
            } else if self.options.screw_friction.is_on() {
                let friction =
                    self.rate_with_friction(s, terms, (&force, &mass), h, start, &mut statics)?;
                (step.rate, step.leg_rate, step.friction_force_n) =
                    (friction.rate, friction.leg_rate, friction.force_n);
            } else {
                let acceleration = match start {
                    Some(factor) => factor
                        .result()
                        .map(|factor| self.model.solve_factored(terms, factor, &force)),
                    None => self.model.solve_acceleration(terms, &force, &mass),
                }
                .map_err(|_| DivergenceReason::SingularMassMatrix)?;
                for i in 0..6 {
                    step.rate[i] = s.rate[i] + h * acceleration[i];
                }
                step.leg_rate = mat6_vec(&terms.jacobian, &step.rate);
            }
            let mut changed = false;
            // The back-EMF follows the motor side.
            let motor_rate = if backlash {
                step.contacts.motor_rate_m_s
            } else {
                step.leg_rate
            };
            for (i, a) in legs.iter().enumerate() {
                let back_emf = a.back_emf_v_s_per_m * motor_rate[i];
                step.limited.voltage_v[i] = command[i];
                match state[i] {
                    LegLimit::Free if limit[i] > 0.0 => {
                        let steady = (command[i] - back_emf) / a.resistance_ohm;
                        let end = steady + (s.current[i] - steady) * decay;
                        if end.abs() > limit[i] {
                            state[i] = LegLimit::Limited(end.signum());
                            changed = true;
                        }
                    }
                    LegLimit::Limited(sign) => {
                        let v = a.resistance_ohm * step.steady_a[i] + back_emf;
                        step.limited.voltage_v[i] = v;
                        if sign * v > sign * voltage_v[i] {
                            state[i] = LegLimit::Free;
                            changed = true;
                        } else if v.abs() > supply {
                            state[i] = LegLimit::Rail;
                            command[i] = supply.copysign(v);
                            changed = true;
                        }
                    }
                    _ => {}
                }
            }
            if !changed {
                break;
            }
        }
        for i in 0..6 {
            step.limited.limiting[i] = matches!(state[i], LegLimit::Limited(_));
        }
        Ok(step)
    }
}

/// The electrical drive of each leg over one exponential step, as [`Plant::rate_with_backlash`]
/// takes it: the force the current pushes the motor side with, `electrical` (N, without the
/// back-EMF term), the damping on the motor side's end-of-step rate, `damping` (N·s/m: the
/// back-EMF's `(1 − φ)(K_t/K_a)(K_b 2πn/p)/R`, none for a leg held at the current limit, plus
/// `N_a/K_a`), and the motor side's mass with it, `mass = M_a/K_a + h·damping` (kg).
struct LegDrive {
    electrical: [f64; 6],
    damping: [f64; 6],
    mass: [f64; 6],
}

impl Plant {
    /// [`LegDrive`] at the voltages `voltage_v` (no current limit):
    /// `F_i = (K_t/K_a)((1 − φ)V_i/R + φI_i)`, `c_i`, `M_a/K_a + h·c_i`.
    fn backlash_drive(&self, s: &FullState, voltage_v: &[f64; 6]) -> LegDrive {
        let phi = self.current_decay.phi;
        let mut drive = LegDrive {
            electrical: [0.0; 6],
            damping: [0.0; 6],
            mass: self.current_decay.leg_mass_kg,
        };
        for (i, a) in self.model.leg_actuators().iter().enumerate() {
            let k = a.force_per_current_n_per_a;
            if self.driven() {
                drive.electrical[i] =
                    k * ((1.0 - phi) * voltage_v[i] / a.resistance_ohm + phi * s.current[i]);
                drive.damping[i] = (1.0 - phi) * k * a.back_emf_v_s_per_m / a.resistance_ohm;
            }
            drive.damping[i] += a.reflected_damping_n_s_per_m;
        }
        drive
    }

    /// The exponential step's `Ẋ⁺` with [`Backlash`] (see `src/backlash.rs`), the contacts at
    /// the end of the step and, with [`ScrewFriction`], its forces `λ`. Per leg `i`, with the
    /// drive `F_i`, `c_i` and `μ_i = M_a/K_a + h·c_i` of [`LegDrive`]:
    /// - a free leg (inside the band) passes no force; its motor side moves on its own,
    ///   `μ_i·u⁺ = (M_a/K_a)·u + h·(F_i + λ_i)`, and its gap by `d⁺ = d + h(L̇⁺ − u⁺)`;
    /// - an engaged leg moves its motor with it (`u⁺ = L̇⁺`): it adds `μ_i` to the step's
    ///   matrix like a rigid leg and the force
    ///   `F_i + λ_i − c_i·L̇ − (M_a/K_a)J̇Ẋ + (M_a/K_a)(u − L̇)/h` (the last term is the motor's
    ///   momentum when it engages; zero while it stays engaged).
    ///
    /// The screw–nut friction `λ_i` acts on the motor side, against its rate `u` (the screw
    /// turning in the nut), with the Stribeck bound at the start-of-step `u`: for a fixed engaged
    /// set the motor rates are linear in `λ`, `u⁺ = u⁺_free + W·λ`, `W = h·J_E·A⁻¹·J_Eᵀ` on the
    /// engaged legs and `h/μ_i` on the diagonal of the free ones (decoupled), and `λ` is the
    /// box-constrained solution of [`solve_friction`]. At rest with every leg engaged and held
    /// (`λ = J⁻ᵀ(VẊ + G) − force` within every static level; `statics` caches `J⁻ᵀ(VẊ + G)`),
    /// nothing is solved and `Ẋ⁺ = 0`; every leg engaged and stuck gives `Ẋ⁺ = 0` exactly too,
    /// and a free leg's stuck motor `u⁺ = 0`.
    ///
    /// The engaged set is found by rounds: a free leg whose gap would leave the band engages at
    /// that end (the gap is set to the end: the motor side's position moves by less than
    /// `h·|L̇ − u|`), an engaged leg whose contact force pulls is released. At most
    /// [`BACKLASH_ROUNDS`] rounds. Each engagement books the Carnot loss `½·m_eff·(L̇ − u)²`,
    /// `1/m_eff = 1/(M_a/K_a) + w`, `w = q/(1 − μ_i q)` the leg side's compliance along the leg
    /// without its own motor (`q = J_i A⁻¹ J_iᵀ` with the step's matrix `A`, Sherman–Morrison).
    fn rate_with_backlash(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        drive: &LegDrive,
        h: f64,
        start: Option<&StepFactor>,
        statics: &mut Option<[f64; 6]>,
    ) -> Result<BacklashStep, DivergenceReason> {
        let width = &self.options.backlash.width_m;
        let legs = self.model.leg_actuators();
        let friction = &self.options.screw_friction;
        let old = &s.backlash;
        let leg_rate = &terms.leg_rate_m_s;
        let mut motor_rate = old.motor_rate_m_s;
        for i in 0..6 {
            if old.side[i] != 0.0 {
                motor_rate[i] = leg_rate[i];
            }
        }
        let bound: [f64; 6] = std::array::from_fn(|i| {
            if friction.static_n[i] > 0.0 {
                friction.level_n(i, motor_rate[i])
            } else {
                0.0
            }
        });
        let inv_h = 1.0 / h;
        let mut side = old.side;
        let mut factor = Ldlt6::ZERO;
        let mut step = BacklashStep {
            rate: s.rate,
            leg_rate: *leg_rate,
            contacts: *old,
            friction_force_n: [0.0; 6],
        };
        for _ in 0..BACKLASH_ROUNDS {
            let mut force = [0.0; 6];
            let mut mass = [0.0; 6];
            for (i, a) in legs.iter().enumerate() {
                if side[i] != 0.0 {
                    let m = a.reflected_mass_kg;
                    force[i] = drive.electrical[i]
                        - drive.damping[i] * leg_rate[i]
                        - m * terms.jacobian_dot_times_rate[i]
                        + m * (motor_rate[i] - leg_rate[i]) * inv_h;
                    mass[i] = drive.mass[i];
                }
            }
            let engaged = side.iter().all(|&x| x != 0.0);
            let rigid = engaged && motor_rate == *leg_rate;
            let held = if rigid {
                self.held_by_friction(s, terms, &force, &bound, statics)?
            } else {
                None
            };
            let (acceleration, lambda) = match held {
                Some(held) => {
                    step.rate = [0.0; 6];
                    ([0.0; 6], held)
                }
                _ => {
                    let factor = match start {
                        Some(start) if rigid && start.leg_mass_kg == mass => start.result(),
                        _ => {
                            let [positive_definite] =
                                self.model.factor_loaded_mass(terms, [&mass], [&mut factor]);
                            if positive_definite {
                                Ok(&factor)
                            } else {
                                Err(SingularMatrix)
                            }
                        }
                    }
                    .map_err(|_| DivergenceReason::SingularMassMatrix)?;
                    let mut acceleration = self.model.solve_factored(terms, factor, &force);
                    let mut lambda = [0.0; 6];
                    let mut all_stuck = false;
                    if friction.is_on() {
                        (lambda, all_stuck) = self.backlash_friction(
                            s,
                            terms,
                            (&side, &motor_rate, &bound),
                            drive,
                            (factor, &mut acceleration),
                            h,
                        );
                    }
                    if engaged && all_stuck {
                        step.rate = [0.0; 6];
                    } else {
                        for i in 0..6 {
                            step.rate[i] = s.rate[i] + h * acceleration[i];
                        }
                    }
                    (acceleration, lambda)
                }
            };
            step.friction_force_n = lambda;
            step.leg_rate = mat6_vec(&terms.jacobian, &step.rate);
            let leg_acceleration = mat6_vec(&terms.jacobian, &acceleration);
            let mut changed = false;
            // Every leg's entries are written below (the impact losses stay `old`'s).
            let next = &mut step.contacts;
            for (i, a) in legs.iter().enumerate() {
                let half = 0.5 * width[i];
                if side[i] != 0.0 {
                    let mut contact = force[i] - mass[i] * leg_acceleration[i];
                    if friction.is_on() {
                        contact += lambda[i];
                    }
                    next.contact_force_n[i] = contact;
                    next.motor_rate_m_s[i] = step.leg_rate[i];
                    next.gap_m[i] = side[i] * half;
                    next.side[i] = side[i];
                    if width[i] > 0.0 && side[i] * contact > 0.0 {
                        side[i] = 0.0;
                        changed = true;
                    }
                } else {
                    let u = if !friction.is_on() {
                        (a.reflected_mass_kg * motor_rate[i] + h * drive.electrical[i])
                            / drive.mass[i]
                    } else if bound[i] > 0.0 && lambda[i].abs() < bound[i] {
                        0.0
                    } else {
                        (a.reflected_mass_kg * motor_rate[i]
                            + h * (drive.electrical[i] + lambda[i]))
                            / drive.mass[i]
                    };
                    let gap = old.gap_m[i] + h * (step.leg_rate[i] - u);
                    next.contact_force_n[i] = 0.0;
                    next.motor_rate_m_s[i] = u;
                    next.gap_m[i] = gap.clamp(-half, half);
                    next.side[i] = 0.0;
                    if gap.abs() > half {
                        side[i] = gap.signum();
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        for (i, a) in legs.iter().enumerate() {
            let closing = leg_rate[i] - old.motor_rate_m_s[i];
            if old.side[i] == 0.0 && step.contacts.side[i] != 0.0 && closing != 0.0 {
                // `factor` is the step's matrix whenever a leg engages with a closing speed
                // (the step is not `rigid`).
                let column = factor.solve(&terms.jacobian[i]);
                let q = crate::linalg::dot6(&terms.jacobian[i], &column);
                let w = q / (1.0 - drive.mass[i] * q);
                let effective_mass = 1.0 / (1.0 / a.reflected_mass_kg + w);
                step.contacts.impact_loss_j += 0.5 * effective_mass * closing * closing;
            }
        }
        Ok(step)
    }

    /// With [`ScrewFriction`], at rest: the forces `λ = J⁻ᵀ(VẊ + G) − force` that hold every leg
    /// where each is within its static level `bound` (`statics` caches `J⁻ᵀ(VẊ + G)` of the
    /// state); `None` otherwise.
    fn held_by_friction(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        force: &[f64; 6],
        bound: &[f64; 6],
        statics: &mut Option<[f64; 6]>,
    ) -> Result<Option<[f64; 6]>, DivergenceReason> {
        if !(s.rate.iter().all(|&r| r == 0.0) && bound.iter().all(|&b| b > 0.0)) {
            return Ok(None);
        }
        let needed = match *statics {
            Some(needed) => needed,
            None => {
                let mut needed = [0.0; 6];
                for i in 0..6 {
                    needed[i] = terms.bias[i] + terms.gravity[i];
                }
                let needed = lu_solve6_transposed(&terms.jacobian, &needed)
                    .map_err(|_| DivergenceReason::SingularJacobian)?;
                *statics = Some(needed);
                needed
            }
        };
        let held: [f64; 6] = std::array::from_fn(|i| needed[i] - force[i]);
        Ok((0..6).all(|i| held[i].abs() < bound[i]).then_some(held))
    }

    /// [`Plant::rate_with_backlash`]'s friction for one engaged set (`side`): the forces `λ` of
    /// [`solve_friction`] on the motor rates `u⁺ = u⁺_free + W·λ`, and whether every leg is
    /// stuck; `acceleration` (`factor`'s solve without friction) gets `A⁻¹J_Eᵀλ_E` added.
    /// Every leg slipping on in its direction (`λ_i = −μ_i·sign(u_i)` and `u⁺_i` keeps the sign
    /// of `u_i`) is tried first: it is then the solution, with one solve instead of seven.
    fn backlash_friction(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        (side, motor_rate, bound): (&[f64; 6], &[f64; 6], &[f64; 6]),
        drive: &LegDrive,
        (factor, acceleration): (&Ldlt6, &mut [f64; 6]),
        h: f64,
    ) -> ([f64; 6], bool) {
        let legs = self.model.leg_actuators();
        let free_motor_rate = |i: usize, lambda: f64| {
            (legs[i].reflected_mass_kg * motor_rate[i] + h * (drive.electrical[i] + lambda))
                / drive.mass[i]
        };
        let guess: [f64; 6] = std::array::from_fn(|i| {
            if bound[i] > 0.0 && motor_rate[i] != 0.0 {
                -bound[i] * motor_rate[i].signum()
            } else {
                0.0
            }
        });
        let engaged_guess: [f64; 6] =
            std::array::from_fn(|i| if side[i] != 0.0 { guess[i] } else { 0.0 });
        let shift = factor.solve(&mat6_t_vec(&terms.jacobian, &engaged_guess));
        let slipping: [f64; 6] = std::array::from_fn(|k| acceleration[k] + shift[k]);
        let rate: [f64; 6] = std::array::from_fn(|k| s.rate[k] + h * slipping[k]);
        let leg_rate = mat6_vec(&terms.jacobian, &rate);
        let slips_on = (0..6).all(|i| {
            let u = if side[i] != 0.0 {
                leg_rate[i]
            } else {
                free_motor_rate(i, guess[i])
            };
            bound[i] == 0.0 || u * motor_rate[i] > 0.0
        });
        if slips_on {
            *acceleration = slipping;
            return (guess, false);
        }
        // Column j of A⁻¹J_Eᵀ is A⁻¹ times row j of J.
        let mut columns = [[0.0; 6]; 6];
        for j in 0..6 {
            if side[j] != 0.0 && bound[j] > 0.0 {
                columns[j] = factor.solve(&terms.jacobian[j]);
            }
        }
        let rate_free: [f64; 6] = std::array::from_fn(|k| s.rate[k] + h * acceleration[k]);
        let leg_rate_free = mat6_vec(&terms.jacobian, &rate_free);
        let mut w = [[0.0; 6]; 6];
        let mut v_free = [0.0; 6];
        for i in 0..6 {
            if side[i] != 0.0 {
                v_free[i] = leg_rate_free[i];
                for j in 0..6 {
                    if side[j] != 0.0 {
                        w[i][j] = h * crate::linalg::dot6(&terms.jacobian[i], &columns[j]);
                    }
                }
            } else {
                v_free[i] = free_motor_rate(i, 0.0);
                w[i][i] = h / drive.mass[i];
            }
        }
        let (lambda, all_stuck) = solve_friction(&w, &v_free, bound, &s.friction_force_n);
        for j in 0..6 {
            if side[j] != 0.0 {
                for k in 0..6 {
                    acceleration[k] += columns[j][k] * lambda[j];
                }
            }
        }
        (lambda, all_stuck)
    }
}

/// Whether `a` and `b` are the same numbers bit for bit (`0.0` and `−0.0` differ).
fn same_bits(a: &[f64; 6], b: &[f64; 6]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Rounds of [`Plant::rate_with_backlash`]'s engaged-set search.
const BACKLASH_ROUNDS: usize = 8;

/// [`Plant::rate_with_backlash`]'s result: `Ẋ⁺`, `L̇⁺ = J·Ẋ⁺`, the contacts after the step and
/// the friction forces.
struct BacklashStep {
    rate: [f64; 6],
    leg_rate: [f64; 6],
    contacts: BacklashState,
    /// The screw friction forces `λ` on the motor sides (zero without [`ScrewFriction`]), N.
    friction_force_n: [f64; 6],
}

/// What a leg limited by [`Driver`]'s current limit takes off its mass in the exponential
/// step's matrix: its back-EMF damping `h·(1 − φ)(K_t/K_a)(K_b 2πn/p)/R`, kg.
fn limited_mass_change_kg(a: &ActuatorConstants, phi: f64, h: f64) -> f64 {
    h * (1.0 - phi) * a.force_per_current_n_per_a * a.back_emf_v_s_per_m / a.resistance_ohm
}

impl Plant {
    /// The leg masses of the exponential step's matrix for the next step: `M_a/K_a + h·c_i`,
    /// and with a current limit, for the legs in `limiting`, without their back-EMF damping
    /// (the set [`Plant::rate_with_current_limit`] starts from).
    fn step_leg_masses(&self, limiting: &[bool; 6]) -> [f64; 6] {
        let mut mass = self.current_decay.leg_mass_kg;
        if self.driven() && self.options.driver.limits_current() {
            let (phi, h) = (self.current_decay.phi, self.plant_step_s);
            for (i, a) in self.model.leg_actuators().iter().enumerate() {
                if limiting[i] {
                    mass[i] -= limited_mass_change_kg(a, phi, h);
                }
            }
        }
        mass
    }
}

/// Rounds of [`Plant::rate_with_current_limit`]'s limited-set search.
const LIMIT_ROUNDS: usize = 8;

/// A leg's state in [`Plant::rate_with_current_limit`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum LegLimit {
    /// Driven at the commanded voltage.
    Free,
    /// Held at `I⁺ = sign·I_max`.
    Limited(f64),
    /// The limit needs more than the supply: driven at the rail.
    Rail,
}

/// [`Plant::rate_with_current_limit`]'s result: `Ẋ⁺`, `L̇⁺`, the voltages and limited legs,
/// each limited leg's steady current `I_ss`, A, and the friction forces.
struct LimitedStep {
    rate: [f64; 6],
    leg_rate: [f64; 6],
    limited: LimitedVoltage,
    steady_a: [f64; 6],
    /// The screw friction forces `λ` of the step (zero without [`ScrewFriction`]), N.
    friction_force_n: [f64; 6],
    /// The [`Backlash`] contacts after the step (the start's without backlash).
    contacts: BacklashState,
}

/// [`Plant::rate_with_friction`]'s result: `Ẋ⁺`, `L̇⁺ = J·Ẋ⁺` and the friction forces `λ`, N.
struct FrictionStep {
    rate: [f64; 6],
    leg_rate: [f64; 6],
    force_n: [f64; 6],
}

impl FrictionStep {
    /// Every leg stuck: the platform at rest (`Ẋ⁺ = 0` exactly), held by `force_n`.
    fn stuck(force_n: [f64; 6]) -> FrictionStep {
        FrictionStep {
            rate: [0.0; 6],
            leg_rate: [0.0; 6],
            force_n,
        }
    }
}

/// What the outputs of a state are computed from (the parts of [`Plant`] they read, so that
/// the next step's factorisation can be written into the plant in place).
struct OutputContext<'a> {
    model: &'a Model,
    integrator: Integrator,
    envelope_m: (f64, f64),
    /// The leg masses of the exponential step's matrix.
    step_leg_mass_kg: &'a [f64; 6],
}

impl OutputContext<'_> {
    /// The checks of a state the outputs are shown for (envelope, singular J, singular M) and
    /// its pose acceleration (eq. 19) with the Φ it was solved with, which the actuator force
    /// of eq. 14 needs. For `exponential`, the next step's matrix is factorised into
    /// `step_factor` together with eq. 19's (the same operations as one after the other, but
    /// their chains of dependent operations overlap).
    fn output_dynamics(
        &self,
        s: &FullState,
        terms: &DynamicsTerms,
        step_factor: &mut StepFactor,
    ) -> Result<([f64; 6], [f64; 6]), DivergenceReason> {
        check_envelope(self.envelope_m, terms)?;
        if lu_singular6(&terms.jacobian) {
            return Err(DivergenceReason::SingularJacobian);
        }
        let singular_mass = |_| DivergenceReason::SingularMassMatrix;
        if self.integrator != Integrator::Exponential {
            return self
                .model
                .pose_acceleration_and_phi(terms, &s.current)
                .map_err(singular_mass);
        }
        let eq19_leg_mass = [self.model.actuator().reflected_mass_kg; 6];
        let mut eq19 = Ldlt6::ZERO;
        let [eq19_positive_definite, step_positive_definite] = self.model.factor_loaded_mass(
            terms,
            [&eq19_leg_mass, self.step_leg_mass_kg],
            [&mut eq19, &mut step_factor.factor],
        );
        step_factor.positive_definite = step_positive_definite;
        step_factor.leg_mass_kg = *self.step_leg_mass_kg;
        if !eq19_positive_definite {
            return Err(DivergenceReason::SingularMassMatrix);
        }
        let phi = self.model.leg_force_without_acceleration(terms, &s.current);
        Ok((self.model.solve_factored(terms, &eq19, &phi), phi))
    }
}

/// Legs within one stroke span of their stroke (`envelope_m`), platform joints above the base
/// joints.
fn check_envelope(envelope_m: (f64, f64), terms: &DynamicsTerms) -> Result<(), DivergenceReason> {
    let (min_m, max_m) = envelope_m;
    for (leg, (&length_m, unit)) in terms
        .leg_length_m
        .iter()
        .zip(terms.leg_unit.iter())
        .enumerate()
    {
        if !(length_m >= min_m && length_m <= max_m) {
            return Err(DivergenceReason::LegOutsideEnvelope {
                leg,
                length_m,
                min_m,
                max_m,
            });
        }
        if unit[2].is_nan() || unit[2] <= 0.0 {
            return Err(DivergenceReason::JointBelowBase { leg });
        }
    }
    Ok(())
}

/// Writes the outputs and `[kinetic, potential, magnetic]` energies at `s` in place (`terms` =
/// `Model::terms` at `s`, `(acceleration, phi)` its eq. 19 acceleration and Φ), J.
fn write_outputs(
    (model, backlash): (&Model, &Backlash),
    s: &FullState,
    terms: &DynamicsTerms,
    (acceleration, phi): (&[f64; 6], &[f64; 6]),
    t_s: f64,
    outputs: &mut PlantOutputs,
    stored_j: &mut [f64; 3],
) {
    outputs.t_s = t_s;
    outputs.pose = s.pose;
    outputs.pose_rate = s.rate;
    outputs.leg_length_m = terms.leg_length_m;
    outputs.leg_rate_m_s = terms.leg_rate_m_s;
    let backlash_on = backlash.is_on();
    for (i, (m, &l)) in outputs
        .measured_leg_length_m
        .iter_mut()
        .zip(terms.leg_length_m.iter())
        .enumerate()
    {
        // An encoder on the motor reads, with backlash, the nut position `L − d`, zeroed at
        // the start (`d = −b/2`); a scale on the leg reads `L`.
        let sensed = if backlash_on && backlash.sensor == BacklashSensor::Motor {
            l - (s.backlash.gap_m[i] + 0.5 * backlash.width_m[i])
        } else {
            l
        };
        *m = model.measured_leg_length_m(sensed);
    }
    outputs.current_a = s.current;
    let rotor_rate = if backlash_on {
        outputs.actuator_force_n = s.backlash.contact_force_n;
        &s.backlash.motor_rate_m_s
    } else {
        outputs.actuator_force_n = model.actuator_force_from_phi_n(terms, phi, acceleration);
        &terms.leg_rate_m_s
    };
    let rigid_j = 0.5 * crate::linalg::dot6(&s.rate, &mat6_vec(&terms.mass, &s.rate));
    let inductance = model.actuator().inductance_h;
    *stored_j = [
        rigid_j + model.rotor_kinetic_energy_j(rotor_rate),
        model.potential_energy_from_legs_j(s.pose[2], &terms.leg_length_m, &terms.leg_unit),
        0.5 * inductance * s.current.iter().map(|i| i * i).sum::<f64>(),
    ];
}

/// Closed-form statics: the voltages that hold the platform at rest at `pose`:
/// `JᵀF = G`, `I = (K_a/K_t)·F = (K_a/K_t)·J^{-T}·G`, `V = R·I` (each leg with its own `K_t`).
pub fn hold_voltages(params: &Params, pose: &[f64; 6]) -> Result<[f64; 6], ModelError> {
    let model = Model::new(params)?;
    let terms = model.terms(pose, &[0.0; 6]);
    let force = lu_solve6_transposed(&terms.jacobian, &terms.gravity)
        .map_err(|_| ModelError::SingularPose { pose: *pose })?;
    let mut volts = [0.0; 6];
    for ((v, f), a) in volts
        .iter_mut()
        .zip(force.iter())
        .zip(model.leg_actuators())
    {
        *v = a.resistance_ohm * f / a.force_per_current_n_per_a;
    }
    Ok(volts)
}
