//! What every plant step reads and none changes: the model, the integrator and its step, the
//! options, the exponential step's constants and the envelope and bounds of the divergence
//! checks.

use super::exponential::CurrentDecay;
use super::{MotorCircuit, PlantOptions};
use crate::driver::Bridges;
use crate::dynamics::Model;
use crate::integrator::Integrator;

/// Bound on |current|: ten times the stall current at the supply voltage.
const CURRENT_BOUND_STALL_MULTIPLE: f64 = 10.0;

/// [`Plant`]'s fixed part (a new parameter set makes a new one).
#[derive(Debug, Clone)]
pub(super) struct StepSetup {
    pub(super) model: Model,
    pub(super) integrator: Integrator,
    pub(super) plant_step_s: f64,
    pub(super) options: PlantOptions,
    /// Where the legs may be before the plant counts as diverged: one stroke span beyond
    /// either end of the stroke, m.
    pub(super) envelope_m: (f64, f64),
    /// The bound on |current| of the divergence check, A.
    pub(super) current_bound_a: f64,
    pub(super) current_decay: CurrentDecay,
    /// The driver's bridges at the parameters' supply voltage.
    pub(super) bridges: Bridges,
}

impl StepSetup {
    pub(super) fn new(
        model: Model,
        integrator: Integrator,
        plant_step_s: f64,
        options: PlantOptions,
    ) -> StepSetup {
        let params = model.params();
        let span = params.leg.stroke_max_m - params.leg.stroke_min_m;
        let envelope_m = (
            (params.leg.stroke_min_m - span).max(0.25 * params.leg.stroke_min_m),
            params.leg.stroke_max_m + span,
        );
        let current_bound_a = CURRENT_BOUND_STALL_MULTIPLE * params.drive.supply_voltage_v
            / params.motor.resistance_ohm;
        let driven = options.motor_circuit == MotorCircuit::Driven;
        let current_decay = CurrentDecay::new(&model, driven, plant_step_s);
        let bridges = options.driver.bridges(params.drive.supply_voltage_v);
        StepSetup {
            model,
            integrator,
            plant_step_s,
            options,
            envelope_m,
            current_bound_a,
            current_decay,
            bridges,
        }
    }

    pub(super) fn driven(&self) -> bool {
        self.options.motor_circuit == MotorCircuit::Driven
    }
}
