//! How a plant is set up: the motor circuit and the optional plant effects.

use serde::{Deserialize, Serialize};

use crate::backlash::Backlash;
use crate::driver::Driver;
use crate::friction::ScrewFriction;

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

/// Options of [`Plant::with_options`](super::Plant::with_options).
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
