//! `rk4`: classical Runge–Kutta on the state, one plant step from a state to the next (the
//! continuous-time reference).

use super::setup::StepSetup;
use super::state::State;
use super::DivergenceReason;
use crate::dynamics::DynamicsTerms;

impl StepSetup {
    /// Classical RK4 on the state, with the voltages held over the step: the state after one
    /// plant step `h` from `s` (`terms` = `Model::terms` at `s`).
    pub(super) fn rk4_step(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        voltage_v: &[f64; 6],
        h: f64,
    ) -> Result<State, DivergenceReason> {
        let stage = |state: &State| {
            let stage_terms = self.model.terms(&state.shown.pose, &state.shown.pose_rate);
            self.derivative(state, &stage_terms, voltage_v)
        };
        let (k1, _) = self.derivative(s, terms, voltage_v)?;
        let (k2, _) = stage(&s.add_scaled(&k1, 0.5 * h))?;
        let (k3, _) = stage(&s.add_scaled(&k2, 0.5 * h))?;
        let (k4, _) = stage(&s.add_scaled(&k3, h))?;
        let mut next = s.add_scaled(&k1, h / 6.0);
        next = next.add_scaled(&k2, h / 3.0);
        next = next.add_scaled(&k3, h / 3.0);
        next = next.add_scaled(&k4, h / 6.0);
        Ok(next)
    }
}
