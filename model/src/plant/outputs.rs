//! What the plant shows: its outputs after a step and the energy ledger.

use serde::Serialize;

#[cfg(doc)]
use crate::{Backlash, ScrewFriction};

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
