//! Closed-form statics: the voltages that hold the platform at rest.

use super::ModelError;
use crate::dynamics::Model;
use crate::linalg::lu_solve6_transposed;
use crate::params::Params;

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
