//! `euler`: the paper's discrete model, eqs. (16)–(20), one plant step from a state to the next.

use super::setup::StepSetup;
use super::state::State;
use super::DivergenceReason;
use crate::dynamics::DynamicsTerms;

impl StepSetup {
    /// The paper's discrete model, eqs. (16)–(20): the state after one plant step `h` from `s`
    /// (`terms` = `Model::terms` at `s`) under `voltage_v`.
    pub(super) fn euler_step(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        voltage_v: &[f64; 6],
        h: f64,
    ) -> Result<State, DivergenceReason> {
        let (d, leg_rate) = self.derivative(s, terms, voltage_v)?;
        // Eqs. (16), (17) and the energy flows: forward Euler.
        let mut next = s.add_scaled(&d, h);
        // Eq. (18): I_{k+1} = (T/L)V_k + ((L − TR)/L)I_k − (T·K_b·2πn/(L p))·L̇_k, L̇_k = J_kẊ_k (20).
        if self.driven() {
            for (i, a) in self.model.leg_actuators().iter().enumerate() {
                let l = a.inductance_h;
                next.shown.current_a[i] = h / l * voltage_v[i]
                    + (l - h * a.resistance_ohm) / l * s.shown.current_a[i]
                    - h * a.back_emf_v_s_per_m / l * leg_rate[i];
            }
        }
        Ok(next)
    }
}
