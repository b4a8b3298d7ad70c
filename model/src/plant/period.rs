//! One controller period: `round(period/h)` plant steps under held voltages from the plant's
//! state, then the cache of the state reached. It changes nothing of the plant: it returns the
//! new state and writes its cache into a spare one, and [`Plant::step`]
//! keeps both only if the whole period succeeded.

use super::cache::StepCache;
use super::setup::StepSetup;
use super::state::State;
use super::PlantError;
use crate::integrator::Integrator;

/// Whether `a` and `b` are the same numbers bit for bit (`0.0` and `−0.0` differ).
fn same_bits(a: &[f64; 6], b: &[f64; 6]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl StepSetup {
    /// `substeps` plant steps under `applied` volts from `state`, whose cache is `cache`; the
    /// state reached, its cache written into `next_cache` (whose content before does not
    /// matter).
    pub(super) fn period(
        &self,
        (state, cache): (&State, &StepCache),
        applied: &[f64; 6],
        substeps: u64,
        next_cache: &mut StepCache,
    ) -> Result<State, PlantError> {
        let h = self.plant_step_s;
        let mut s = state.clone();
        // Whether `next_cache.terms` holds the terms at `s` (else `cache.terms` does).
        let mut terms_moved = false;
        // The stuck test's statics at those terms, if solved.
        let mut statics = cache.held_statics;
        for substep in 0..substeps {
            let terms = if terms_moved {
                &next_cache.terms
            } else {
                &cache.terms
            };
            let result = match self.integrator {
                Integrator::Euler => self.euler_step(&s, terms, applied, h),
                Integrator::Rk4 => self.rk4_step(&s, terms, applied, h),
                // The first plant step starts from the state the outputs were shown for: its
                // envelope is checked and its matrix factorised (`StepCache::derive`).
                Integrator::Exponential => {
                    let start = (substep == 0).then_some(&cache.step_factor);
                    self.exponential_step(&s, terms, applied, h, (start, &mut statics))
                }
            };
            let mut next = result.map_err(|reason| self.diverged(reason, &s))?;
            next.steps += 1;
            next.shown.t_s = next.steps as f64 * h;
            self.check_state(&next)
                .map_err(|reason| self.diverged(reason, &next))?;
            // Needed by the next plant step or, after the last one, by the cache; a stuck
            // platform's `(X, Ẋ)` is bit for bit the last one, whose terms these are.
            let unchanged = same_bits(&next.shown.pose, &s.shown.pose)
                && same_bits(&next.shown.pose_rate, &s.shown.pose_rate);
            s = next;
            if !unchanged {
                self.model
                    .terms_into(&s.shown.pose, &s.shown.pose_rate, &mut next_cache.terms);
                terms_moved = true;
                statics = None;
            }
        }
        if !terms_moved {
            next_cache.terms = cache.terms;
        }
        next_cache.held_statics = statics;
        next_cache
            .derive(self, &s)
            .map_err(|reason| self.diverged(reason, &s))?;
        Ok(s)
    }
}
