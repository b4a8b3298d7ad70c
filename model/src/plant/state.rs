//! The integrated state of the plant: what [`Plant::state`](super::Plant::state) shows (t, X,
//! Ẋ, I), the energy flows, the screw friction forces, the driver's current limit and the
//! backlash contacts. It exists once, in the plant; a controller period makes a new one and
//! the plant keeps it only if the whole period succeeds.

use serde::{Deserialize, Serialize};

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

/// Everything integrated: time, mechanics and currents (`shown`), the energy flows
/// `[electrical in, copper, friction, emf mismatch, dry friction]`, and the screw friction
/// forces of the last plant step (N; they start the next step's friction solve).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct State {
    /// `t`, `X`, `Ẋ`, `I`: the part [`Plant::state`](super::Plant::state) shows.
    pub(super) shown: PlantState,
    /// Plant steps since t = 0 (`t = steps·h`).
    pub(super) steps: u64,
    pub(super) energy: [f64; 5],
    pub(super) friction_force_n: [f64; 6],
    /// The driver's current limit of the last plant step: the voltage applied (V) and whether
    /// each leg was limited (zero and false without a current limit).
    pub(super) limited: LimitedVoltage,
    /// The backlash contacts (zero without [`Backlash`](crate::Backlash)).
    pub(super) backlash: BacklashState,
}

/// [`State`]'s backlash part.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct BacklashState {
    /// Gap `d = L − s` of each leg (leg length minus the nut position the screw sets), m,
    /// within ±b/2.
    pub(super) gap_m: [f64; 6],
    /// Motor-side rate `u` along the leg, m/s (`θ̇_m = (2πn/p)·u`).
    pub(super) motor_rate_m_s: [f64; 6],
    /// The end of the band each leg touches: −1 (`d = −b/2`), +1 (`d = +b/2`), 0 inside.
    pub(super) side: [f64; 6],
    /// The contact force on the leg side over the last plant step, N; positive extends.
    pub(super) contact_force_n: [f64; 6],
    /// The Carnot losses of the engagements so far, J.
    pub(super) impact_loss_j: f64,
}

/// [`State`]'s driver part.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct LimitedVoltage {
    pub(super) voltage_v: [f64; 6],
    pub(super) limiting: [bool; 6],
}

impl State {
    /// The state at t = 0: `pose`, `pose_rate`, zero current and energies, no contacts.
    pub(super) fn initial(pose: [f64; 6], pose_rate: [f64; 6]) -> State {
        State {
            shown: PlantState {
                t_s: 0.0,
                pose,
                pose_rate,
                current_a: [0.0; 6],
            },
            steps: 0,
            energy: [0.0; 5],
            friction_force_n: [0.0; 6],
            limited: LimitedVoltage::default(),
            backlash: BacklashState::default(),
        }
    }
}
