//! The driver's current limit in the exponential step: a limited leg's end-of-step current held
//! at `±I_max` through eq. 8's closed form, the limited set found by rounds.

use super::cache::StepFactor;
use super::exponential::{steady_current_a, CurrentDecay, StepForces};
use super::setup::StepSetup;
use super::state::State;
use super::DivergenceReason;
use crate::dynamics::DynamicsTerms;

impl StepSetup {
    /// The leg masses of the exponential step's matrix for the next step: `M_a/K_a + h·c_i`,
    /// and with a current limit, for the legs in `limiting`, without their back-EMF damping
    /// (the set [`StepSetup::rate_with_current_limit`] starts from).
    pub(super) fn step_leg_masses(&self, limiting: &[bool; 6]) -> [f64; 6] {
        let decay = &self.current_decay;
        let mut mass = decay.leg_mass_kg;
        if self.driven() && self.options.driver.limits_current() {
            for i in 0..6 {
                if limiting[i] {
                    mass[i] = decay.limited_leg_mass_kg[i];
                }
            }
        }
        mass
    }
}

impl StepSetup {
    /// Each leg's steady current `I_ss = (V − K_b(2πn/p)·u⁺)/R` of a step made at `voltage_v`
    /// without the current limit, with the motor sides' end-of-step rates `motor_rate`, if no
    /// leg's end-of-step current `I_ss + (I − I_ss)e^{−a}` passes its limit (the test of
    /// [`StepSetup::rate_with_current_limit`]'s first round for legs that start free); `None`
    /// if one does.
    pub(super) fn steady_currents_within_limit(
        &self,
        s: &State,
        voltage_v: &[f64; 6],
        motor_rate: &[f64; 6],
    ) -> Option<[f64; 6]> {
        let limit = &self.options.driver.current_limit_a;
        let mut steady_a = [0.0; 6];
        for (i, a) in self.model.leg_actuators().iter().enumerate() {
            let steady = steady_current_a(a, voltage_v[i], motor_rate[i]);
            let end = self
                .current_decay
                .end_current_a(steady, s.shown.current_a[i]);
            if limit[i] > 0.0 && end.abs() > limit[i] {
                return None;
            }
            steady_a[i] = steady;
        }
        Some(steady_a)
    }
}

/// Rounds of [`StepSetup::rate_with_current_limit`]'s limited-set search.
const LIMIT_ROUNDS: usize = 8;

/// A leg's state in [`StepSetup::rate_with_current_limit`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum LegLimit {
    /// Driven at the commanded voltage.
    Free,
    /// Held at `I⁺ = sign·I_max`.
    Limited(f64),
    /// The limit needs more than the supply: driven at the rail.
    Rail,
}

/// [`StepSetup::rate_with_current_limit`]'s result besides what it writes into the next state:
/// `L̇⁺`, each limited leg's steady current `I_ss`, and each other leg's
/// `(V − K_b(2πn/p)·L̇⁺)/R` at its voltage `V` (A).
pub(super) struct LimitedCurrents {
    pub(super) leg_rate: [f64; 6],
    pub(super) steady_a: [f64; 6],
    pub(super) free_steady_a: [f64; 6],
}

impl StepSetup {
    /// The exponential step's `Ẋ⁺` under [`Driver`]'s current limit (`leg_force` as in
    /// [`StepSetup::exponential_step`], for the commanded `voltage_v`). A limited leg's steady
    /// current is fixed at `I_ss = (±I_max − I₀e^{−a})/(1 − e^{−a})`, so that `I⁺ = ±I_max`:
    /// its electrical force becomes `K_t/K_a·((1 − φ)I_ss + φI₀)` and its back-EMF term leaves
    /// the step's matrix (`c_i` without `(1 − φ)(K_t/K_a)(K_b 2πn/p)/R`); its voltage is then
    /// `V = R·I_ss + K_b(2πn/p)·L̇⁺`. The limited set is found by rounds, starting from the
    /// legs the last step limited (whose matrix `start` holds, factorised at the outputs with
    /// the next step's: a step that limits the same legs as the last factorises nothing): a free leg whose
    /// `|I⁺|` would pass `I_max` is limited; a limited leg is released when its voltage would
    /// drive harder than commanded, or put on the supply rail (free, no longer exact) when the
    /// voltage it needs is beyond it. At most [`LIMIT_ROUNDS`] rounds. With [`ScrewFriction`],
    /// each round's `Ẋ⁺` is [`StepSetup::rate_with_friction`]'s for that round's forces and matrix
    /// (the limited legs' current is then fixed, so the friction problem is the same linear
    /// complementarity problem in the leg rates). With [`Backlash`], each round's is
    /// [`StepSetup::rate_with_backlash`]'s for that round's [`LegDrive`] (a limited leg's motor
    /// side driven by `(K_t/K_a)((1 − φ)I_ss + φI₀)` without back-EMF damping), and the
    /// back-EMF of the limit's tests and voltages is the motor side's, `K_b(2πn/p)·u⁺`.
    /// Writes `Ẋ⁺`, the voltages and limited legs, the friction forces and the backlash contacts
    /// into `next` (`s` with, at most, a step's results written in).
    // Out of line: most steps start with no leg limited and do not need it.
    #[inline(never)]
    pub(super) fn rate_with_current_limit(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        (leg_force, voltage_v): (&[f64; 6], &[f64; 6]),
        (start, statics): (Option<&StepFactor>, &mut Option<[f64; 6]>),
        next: &mut State,
    ) -> Result<LimitedCurrents, DivergenceReason> {
        let legs = self.model.leg_actuators();
        let limit = &self.options.driver.current_limit_a;
        let supply = self.model.params().drive.supply_voltage_v;
        let CurrentDecay {
            decay,
            phi,
            leg_mass_kg,
            limited_leg_mass_kg,
            ..
        } = self.current_decay;
        // The search starts from the legs the last step limited (usually the answer, whose
        // matrix `start` holds then).
        let mut state: [LegLimit; 6] = std::array::from_fn(|i| {
            if s.limited.limiting[i] {
                LegLimit::Limited(s.shown.current_a[i].signum())
            } else {
                LegLimit::Free
            }
        });
        let mut command = *voltage_v;
        let mut step = LimitedCurrents {
            leg_rate: terms.leg_rate_m_s,
            steady_a: [0.0; 6],
            free_steady_a: [0.0; 6],
        };
        let backlash = self.options.backlash.is_on();
        for _ in 0..LIMIT_ROUNDS {
            let mut force = *leg_force;
            let mut mass = leg_mass_kg;
            // With backlash the forces are `LegDrive`'s, made below from `command` and
            // `steady_a`.
            for (i, a) in legs.iter().enumerate() {
                let k = a.force_per_current_n_per_a;
                match state[i] {
                    LegLimit::Free => {}
                    LegLimit::Rail => {
                        if !backlash {
                            force[i] +=
                                k * (1.0 - phi) * (command[i] - voltage_v[i]) / a.resistance_ohm;
                        }
                    }
                    LegLimit::Limited(sign) => {
                        let steady =
                            (sign * limit[i] - s.shown.current_a[i] * decay) / (1.0 - decay);
                        step.steady_a[i] = steady;
                        if !backlash {
                            let free_steady =
                                steady_current_a(a, voltage_v[i], terms.leg_rate_m_s[i]);
                            force[i] += k * (1.0 - phi) * (steady - free_steady);
                        }
                        mass[i] = limited_leg_mass_kg[i];
                    }
                }
            }
            let start = start.filter(|f| f.leg_mass_kg == mass);
            let drive;
            let forces = if backlash {
                let mut limited_drive = self.backlash_drive(s, &command);
                for (i, a) in legs.iter().enumerate() {
                    if let LegLimit::Limited(_) = state[i] {
                        limited_drive.electrical[i] = a.force_per_current_n_per_a
                            * ((1.0 - phi) * step.steady_a[i] + phi * s.shown.current_a[i]);
                        limited_drive.damping[i] = a.reflected_damping_n_s_per_m;
                    }
                }
                limited_drive.mass = mass;
                drive = limited_drive;
                StepForces::Backlash(&drive)
            } else {
                StepForces::Rigid(&force, &mass)
            };
            step.leg_rate =
                self.end_of_step_rate(s, terms, forces, (start, &mut *statics), next)?;
            let mut changed = false;
            // The back-EMF follows the motor side.
            let motor_rate = if backlash {
                next.backlash.motor_rate_m_s
            } else {
                step.leg_rate
            };
            for (i, a) in legs.iter().enumerate() {
                next.limited.voltage_v[i] = command[i];
                let mut free_steady = None;
                match state[i] {
                    LegLimit::Free if limit[i] > 0.0 => {
                        let steady = steady_current_a(a, command[i], motor_rate[i]);
                        let end = self
                            .current_decay
                            .end_current_a(steady, s.shown.current_a[i]);
                        if end.abs() > limit[i] {
                            state[i] = LegLimit::Limited(end.signum());
                            changed = true;
                        } else {
                            free_steady = Some(steady);
                        }
                    }
                    LegLimit::Limited(sign) => {
                        let v = a.resistance_ohm * step.steady_a[i]
                            + a.back_emf_v_s_per_m * motor_rate[i];
                        next.limited.voltage_v[i] = v;
                        if sign * v > sign * voltage_v[i] {
                            state[i] = LegLimit::Free;
                            changed = true;
                        } else if v.abs() > supply {
                            state[i] = LegLimit::Rail;
                            command[i] = supply.copysign(v);
                            changed = true;
                        }
                    }
                    _ => {}
                }
                if !matches!(state[i], LegLimit::Limited(_)) {
                    step.free_steady_a[i] = free_steady.unwrap_or_else(|| {
                        steady_current_a(a, next.limited.voltage_v[i], motor_rate[i])
                    });
                }
            }
            if !changed {
                break;
            }
        }
        for i in 0..6 {
            next.limited.limiting[i] = matches!(state[i], LegLimit::Limited(_));
        }
        Ok(step)
    }
}
