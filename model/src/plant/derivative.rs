//! The time derivative of the state (eqs. 2, 5, 10, 14, 19) and the power flows of the energy
//! ledger: what `euler` and `rk4` integrate (the flows also serve `exponential`).

use super::cache::check_envelope;
use super::setup::StepSetup;
use super::state::State;
use super::DivergenceReason;
use crate::dynamics::DynamicsTerms;

/// `d/dt` of [`State`]'s integrated parts: `Ẋ`, `Ẍ`, `İ` and the flows
/// `[electrical in, copper, friction, emf mismatch]` (the dry friction loss has no flow here:
/// friction needs `exponential`).
pub(super) struct Derivative {
    pose: [f64; 6],
    rate: [f64; 6],
    current: [f64; 6],
    energy: [f64; 4],
}

impl State {
    /// `self + h·d`.
    pub(super) fn add_scaled(&self, d: &Derivative, h: f64) -> State {
        let mut out = self.clone();
        let shown = &mut out.shown;
        for i in 0..6 {
            shown.pose[i] += h * d.pose[i];
            shown.pose_rate[i] += h * d.rate[i];
            shown.current_a[i] += h * d.current[i];
        }
        for i in 0..4 {
            out.energy[i] += h * d.energy[i];
        }
        out
    }
}

impl StepSetup {
    /// Time derivative of the state (eqs. 2, 5, 10, 14, 19) and the power flows.
    /// Returns the derivative and the leg rates `L̇ = JẊ`.
    /// `terms` must be `Model::terms` at `s`.
    pub(super) fn derivative(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        voltage_v: &[f64; 6],
    ) -> Result<(Derivative, [f64; 6]), DivergenceReason> {
        check_envelope(self.envelope_m, terms)?;
        let current = &s.shown.current_a;
        let acceleration = self
            .model
            .pose_acceleration(terms, current)
            .map_err(|_| DivergenceReason::SingularMassMatrix)?;
        let flows = self.power_flows(voltage_v, current, &terms.leg_rate_m_s);
        let mut d = Derivative {
            pose: s.shown.pose_rate,
            rate: acceleration,
            current: [0.0; 6],
            energy: flows,
        };
        if self.driven() {
            for i in 0..6 {
                d.current[i] =
                    self.model
                        .current_rate_a_s(i, voltage_v[i], current[i], terms.leg_rate_m_s[i]);
            }
        }
        Ok((d, terms.leg_rate_m_s))
    }

    /// `[ΣV·I, R·ΣI², Σ(N_a/K_a)_i·L̇_i², Σ(K_b − K_t)_i·(2πn/p)·L̇_i·I_i]`, W (each leg with
    /// its own motor constants).
    pub(super) fn power_flows(
        &self,
        voltage_v: &[f64; 6],
        current_a: &[f64; 6],
        leg_rate_m_s: &[f64; 6],
    ) -> [f64; 4] {
        let mut p = [0.0; 4];
        for (i, a) in self.model.leg_actuators().iter().enumerate() {
            if self.driven() {
                p[0] += voltage_v[i] * current_a[i];
                p[1] += a.resistance_ohm * current_a[i] * current_a[i];
                p[3] += a.emf_mismatch_v_s_per_m * leg_rate_m_s[i] * current_a[i];
            }
            p[2] += a.reflected_damping_n_s_per_m * leg_rate_m_s[i] * leg_rate_m_s[i];
        }
        p
    }
}
