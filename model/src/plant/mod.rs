//! The plant: zero-order-hold stepping with a chosen integrator, outputs, energy ledger,
//! divergence detection, and the closed-form hold voltages.
//!
//! [`Plant`] keeps one integrated state (`state.rs`) and the cache derived from it and the
//! model (`cache.rs`); a controller period (`period.rs`) makes the next state and its cache
//! from them with one of the schemes (`euler.rs`, `rk4.rs`, `exponential.rs`, each a function
//! from a state to the next), and the plant keeps the pair only if the whole period succeeds.

mod backlash_step;
mod cache;
mod current_limit;
mod derivative;
mod divergence;
mod error;
mod euler;
mod exponential;
mod friction_step;
mod hold;
mod options;
mod outputs;
mod period;
mod rk4;
mod setup;
mod state;

pub use divergence::DivergenceReason;
pub use error::{ModelError, PlantError};
pub use hold::hold_voltages;
pub use options::{MotorCircuit, PlantOptions};
pub use outputs::{EnergyLedger, PlantOutputs};
pub use state::PlantState;

use cache::StepCache;
use setup::StepSetup;
use state::State;

use crate::dynamics::Model;
use crate::integrator::Integrator;
use crate::kinematics::inverse_kinematics;
use crate::params::Params;
use crate::stroke::check_stroke;
#[cfg(doc)]
use crate::{Backlash, Driver, ScrewFriction};

/// Tolerance on "period is an integer multiple of the plant step", relative.
const PERIOD_MULTIPLE_TOLERANCE: f64 = 1e-9;

/// The simulated Stewart platform. Create with [`Plant::new`], advance with [`Plant::step`].
#[derive(Debug, Clone)]
pub struct Plant {
    setup: StepSetup,
    state: State,
    /// Derived from `(setup.model, state)`.
    cache: Box<StepCache>,
    /// Where a period writes the cache of the state it reaches: swapped with `cache` when the
    /// period succeeds, its content meaningless otherwise.
    spare_cache: Box<StepCache>,
    applied_voltage_v: [f64; 6],
    stored_at_start_j: f64,
    /// The last controller period `step` was given and its number of plant steps.
    last_period: (f64, u64),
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
        let mut state = State::initial(initial_pose, initial_pose_rate);
        let terms = model.terms(&initial_pose, &initial_pose_rate);
        if options.backlash.is_on() {
            // Every nut starts on its lower flank (the legs carry the platform in compression),
            // the motor turning with its leg.
            let backlash = &mut state.backlash;
            backlash.motor_rate_m_s = terms.leg_rate_m_s;
            for i in 0..6 {
                backlash.gap_m[i] = -0.5 * options.backlash.width_m[i];
                backlash.side[i] = -1.0;
            }
        }
        let setup = StepSetup::new(model, integrator, plant_step_s, options);
        let cache = StepCache::new(&setup, &state, terms)
            .map_err(|_| ModelError::SingularPose { pose: initial_pose })?;
        let mut plant = Plant {
            setup,
            state,
            spare_cache: Box::new(cache.clone()),
            cache: Box::new(cache),
            applied_voltage_v: [0.0; 6],
            stored_at_start_j: 0.0,
            last_period: (f64::NAN, 0),
        };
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
        let applied = self
            .setup
            .bridges
            .voltages_v(voltages_v, &self.state.shown.current_a);
        let state = self.setup.period(
            (&self.state, &self.cache),
            &applied,
            substeps,
            &mut self.spare_cache,
        )?;
        self.applied_voltage_v = if self.setup.options.driver.limits_current() {
            state.limited.voltage_v
        } else {
            applied
        };
        self.state = state;
        std::mem::swap(&mut self.cache, &mut self.spare_cache);
        Ok(())
    }

    /// Replaces the parameter set mid-run (a payload put on the platform, a sagging supply, a
    /// worn motor), keeping the state `(X, Ẋ, I)` and the time. The geometry and the stroke must
    /// not change (the state is only meaningful for the same legs). The energy ledger stays
    /// balanced: the stored energy the change adds (e.g. `Δm·g·z` for a payload) is booked
    /// as if it had been there at the start.
    pub fn set_params(&mut self, params: &Params) -> Result<(), ModelError> {
        let old = self.setup.model.params();
        if params.geometry != old.geometry
            || params.leg.stroke_min_m != old.leg.stroke_min_m
            || params.leg.stroke_max_m != old.leg.stroke_max_m
        {
            return Err(ModelError::GeometryChangedMidRun);
        }
        let stored_before_j = self.energy().stored_j();
        let old = &self.setup;
        let setup = StepSetup::new(
            Model::new(params)?,
            old.integrator,
            old.plant_step_s,
            old.options,
        );
        let shown = &self.state.shown;
        let terms = setup.model.terms(&shown.pose, &shown.pose_rate);
        let cache = StepCache::new(&setup, &self.state, terms)
            .map_err(|_| ModelError::SingularPose { pose: shown.pose })?;
        self.setup = setup;
        *self.cache = cache;
        self.stored_at_start_j += self.energy().stored_j() - stored_before_j;
        Ok(())
    }

    /// The state after the last step.
    pub fn state(&self) -> &PlantState {
        &self.state.shown
    }

    /// Outputs at the current state (computed at the end of the last step).
    pub fn outputs(&self) -> PlantOutputs {
        self.cache.outputs.clone()
    }

    /// The energy ledger at the current state (stored energies computed at the end of the last
    /// step, flows integrated since t = 0).
    pub fn energy(&self) -> EnergyLedger {
        let s = &self.state;
        let [kinetic_j, potential_j, magnetic_j] = self.cache.stored_j;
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
        self.setup.model.params()
    }

    /// The model (geometry, actuator constants, M, V, G, J).
    pub fn model(&self) -> &Model {
        &self.setup.model
    }

    /// The integrator.
    pub fn integrator(&self) -> Integrator {
        self.setup.integrator
    }

    /// The plant step h, s.
    pub fn plant_step_s(&self) -> f64 {
        self.setup.plant_step_s
    }

    /// The screw friction force of each leg over the last plant step (zero without
    /// [`ScrewFriction`]), N along the leg; positive extends.
    pub fn screw_friction_force_n(&self) -> [f64; 6] {
        self.state.friction_force_n
    }

    /// The voltages applied during the last plant step (commanded, clipped to ±supply, on the
    /// PWM grid of [`Driver`], reduced by its current limit), V.
    pub fn applied_voltages_v(&self) -> [f64; 6] {
        self.applied_voltage_v
    }

    /// The [`Backlash`] gap `d = L − s` of each leg (leg length minus the nut position the
    /// screw sets; within ±b/2, −b/2 at the start), m; zero without backlash.
    pub fn backlash_gap_m(&self) -> [f64; 6] {
        self.state.backlash.gap_m
    }

    /// The [`Backlash`] motor-side rate `u` of each leg along the leg (`θ̇_m = (2πn/p)·u`, what
    /// the back-EMF sees), m/s; zero without backlash.
    pub fn backlash_motor_rate_m_s(&self) -> [f64; 6] {
        self.state.backlash.motor_rate_m_s
    }

    /// Whether [`Driver`]'s current limit held each leg's current in the last plant step.
    pub fn current_limiting(&self) -> [bool; 6] {
        self.state.limited.limiting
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
            plant_step_s: self.setup.plant_step_s,
        };
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(err);
        }
        let h = self.setup.plant_step_s;
        let count = (period_s / h).round();
        if count < 1.0 || (count * h - period_s).abs() > PERIOD_MULTIPLE_TOLERANCE * period_s {
            return Err(err);
        }
        Ok(count as u64)
    }
}
