//! Screw friction in the exponential step: the end-of-step rate `Ẋ⁺` with the box-constrained
//! friction forces `λ` of [`solve_friction`] (stick or slip per leg), and the static test of a
//! platform held at rest.

use super::cache::StepFactor;
use super::setup::StepSetup;
use super::state::State;
use super::DivergenceReason;
use crate::dynamics::DynamicsTerms;
use crate::friction::solve_friction;
use crate::linalg::{lu_solve6_transposed, mat6_vec};

/// Every leg stuck: the platform at rest (`Ẋ⁺ = 0` exactly, written into `next`), held by
/// `force_n`; returns `L̇⁺ = 0`.
fn stuck(next: &mut State, force_n: [f64; 6]) -> [f64; 6] {
    (next.shown.pose_rate, next.friction_force_n) = ([0.0; 6], force_n);
    [0.0; 6]
}

impl StepSetup {
    /// The exponential step's end-of-step leg rates `L̇⁺ = J·Ẋ⁺` with the screw friction forces
    /// `λ` of [`ScrewFriction`], `Ẋ⁺` and `λ` written into `next` (`leg_force`: every other leg
    /// force of the step). The step is
    /// linear in `λ`: `Ẋ⁺ = Ẋ⁺_free + h·A⁻¹Jᵀλ` with `A = M + Jᵀ·diag(leg_mass)·J`, so
    /// `L̇⁺ = L̇⁺_free + W·λ`, `W = h·J·A⁻¹·Jᵀ`, and `λ` is the box-constrained solution of
    /// [`solve_friction`] with bounds the Stribeck levels at the start-of-step leg rates.
    /// Two cheaper cases are tried first, each exact when its condition holds: at rest with
    /// every leg stuck (`Ẋ⁺ = 0`, `λ = J⁻ᵀ(VẊ + G) − leg_force` within every static level), and
    /// every leg slipping on in its direction (`λ_i = −μ_i·sign(L̇_i)`, and `L̇⁺_i` keeps that
    /// sign). With every leg stuck, `Ẋ⁺` is set to exactly zero (J is invertible). `statics`
    /// caches `J⁻ᵀ(VẊ + G)` across calls on the same state (`None`: not solved yet).
    pub(super) fn rate_with_friction(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        (leg_force, leg_mass): (&[f64; 6], &[f64; 6]),
        h: f64,
        (start, statics): (Option<&StepFactor>, &mut Option<[f64; 6]>),
        next: &mut State,
    ) -> Result<[f64; 6], DivergenceReason> {
        let friction = &self.options.screw_friction;
        let leg_rate = &terms.leg_rate_m_s;
        let bound = friction.bounds_n(leg_rate);
        if let Some(held) = self.held_by_friction(s, terms, leg_force, &bound, statics)? {
            return Ok(stuck(next, held));
        }
        let mut local = None;
        let factor = self.factor_for(terms, start, leg_mass, &mut local)?;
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
        let mut rate: [f64; 6] =
            std::array::from_fn(|i| s.shown.pose_rate[i] + h * acceleration[i]);
        let rate_after = mat6_vec(&terms.jacobian, &rate);
        if (0..6).all(|i| bound[i] == 0.0 || rate_after[i] * leg_rate[i] > 0.0) {
            (next.shown.pose_rate, next.friction_force_n) = (rate, guess);
            return Ok(rate_after);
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
            return Ok(stuck(next, lambda));
        }
        for j in 0..6 {
            let change = lambda[j] - guess[j];
            for k in 0..6 {
                rate[k] += columns[j][k] * change;
            }
        }
        (next.shown.pose_rate, next.friction_force_n) = (rate, lambda);
        Ok(mat6_vec(&terms.jacobian, &rate))
    }

    /// With [`ScrewFriction`], at rest: the forces `λ = J⁻ᵀ(VẊ + G) − force` that hold every leg
    /// where each is within its static level `bound` (`statics` caches `J⁻ᵀ(VẊ + G)` of the
    /// state); `None` otherwise.
    pub(super) fn held_by_friction(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        force: &[f64; 6],
        bound: &[f64; 6],
        statics: &mut Option<[f64; 6]>,
    ) -> Result<Option<[f64; 6]>, DivergenceReason> {
        if !(s.shown.pose_rate.iter().all(|&r| r == 0.0) && bound.iter().all(|&b| b > 0.0)) {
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
}
