//! `exponential`: the current exact over the step (eq. 8's closed form for a constant
//! back-EMF), the mechanics by semi-implicit Euler with the back-EMF at the end-of-step leg
//! rate; one plant step from a state to the next. Screw friction, the driver's current limit
//! and backlash solve the step's end-of-step rate (`friction_step.rs`, `current_limit.rs`,
//! `backlash_step.rs`).

use super::backlash_step::LegDrive;
use super::cache::{check_envelope, StepFactor};
use super::setup::StepSetup;
use super::state::State;
use super::DivergenceReason;
use crate::dynamics::{ActuatorConstants, DynamicsTerms, Model};
use crate::linalg::{mat6_vec, Ldlt6, SingularMatrix};

/// What the exponential integrator's step keeps constant for a plant step, a model and a motor
/// circuit (computed once, not every plant step): `e^{−hR/L}`, `φ = (1 − e^{−hR/L})/(hR/L)`,
/// `τ = L/R`, each leg's damping along its axis `c_i` and the mass it adds there,
/// `M_a/K_a + h·c_i`, and that mass for a leg held at the driver's current limit, without the
/// back-EMF damping: `M_a/K_a + h·c_i − h(1 − φ)(K_t/K_a)(K_b 2πn/p)/R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct CurrentDecay {
    pub(super) decay: f64,
    pub(super) phi: f64,
    pub(super) time_constant_s: f64,
    pub(super) leg_damping_n_s_per_m: [f64; 6],
    pub(super) leg_mass_kg: [f64; 6],
    pub(super) limited_leg_mass_kg: [f64; 6],
}

impl CurrentDecay {
    pub(super) fn new(model: &Model, driven: bool, h: f64) -> CurrentDecay {
        // R, L and M_a/K_a are the same on every leg.
        let actuator = model.actuator();
        let exponent = h * actuator.resistance_ohm / actuator.inductance_h;
        let phi = -(-exponent).exp_m1() / exponent;
        let mut leg_damping_n_s_per_m = [0.0; 6];
        let mut leg_mass_kg = [0.0; 6];
        let mut limited_leg_mass_kg = [0.0; 6];
        for (i, a) in model.leg_actuators().iter().enumerate() {
            // c_i = (1 − φ)(K_t/K_a)(K_b 2πn/p)/R + N_a/K_a (see `StepSetup::exponential_step`).
            let electrical_damping = if driven {
                (1.0 - phi) * a.force_per_current_n_per_a * a.back_emf_v_s_per_m / a.resistance_ohm
            } else {
                0.0
            };
            leg_damping_n_s_per_m[i] = electrical_damping + a.reflected_damping_n_s_per_m;
            leg_mass_kg[i] = a.reflected_mass_kg + h * leg_damping_n_s_per_m[i];
            limited_leg_mass_kg[i] = leg_mass_kg[i]
                - h * (1.0 - phi) * a.force_per_current_n_per_a * a.back_emf_v_s_per_m
                    / a.resistance_ohm;
        }
        CurrentDecay {
            decay: (-exponent).exp(),
            phi,
            time_constant_s: actuator.electrical_time_constant_s(),
            leg_damping_n_s_per_m,
            leg_mass_kg,
            limited_leg_mass_kg,
        }
    }
}

impl CurrentDecay {
    /// Eq. 8's current at the end of a plant step from `current_a` towards the steady current
    /// `steady_a`: `I⁺ = I_ss + (I − I_ss)e^{−a}`, A.
    pub(super) fn end_current_a(&self, steady_a: f64, current_a: f64) -> f64 {
        steady_a + (current_a - steady_a) * self.decay
    }
}

/// The forces of one exponential step as the effect that solves its rate takes them: with
/// [`Backlash`](crate::Backlash) each leg's [`LegDrive`], else every other leg force of the step
/// and the step's leg masses.
pub(super) enum StepForces<'a> {
    Backlash(&'a LegDrive),
    Rigid(&'a [f64; 6], &'a [f64; 6]),
}

/// Eq. 8's steady current of a leg driven at `voltage_v` with its motor side at `motor_rate_m_s`
/// along the leg: `I_ss = (V − K_b(2πn/p)·u)/R`, A.
pub(super) fn steady_current_a(a: &ActuatorConstants, voltage_v: f64, motor_rate_m_s: f64) -> f64 {
    (voltage_v - a.back_emf_v_s_per_m * motor_rate_m_s) / a.resistance_ohm
}

impl StepSetup {
    /// Exponential integrator: the current exact over the step for a constant back-EMF, the
    /// mechanics by semi-implicit Euler. The back-EMF is taken at the end-of-step leg rate
    /// `L̇⁺ = J·Ẋ⁺`, which makes the electrical damping implicit (linear in Ẍ, folded into the
    /// SPD solve) and the scheme stable for `h ≫ L/R`. With `a = hR/L`, `φ = (1 − e^{−a})/a`,
    /// `I_ss = (V − K_b(2πn/p)L̇⁺)/R`:
    /// `Ī = I_ss + φ(I − I_ss)` (mean current over the step),
    /// `(M + Jᵀ·diag(M_a/K_a + h·c_i)·J)Ẍ = Jᵀ(K_t/K_a·Ī|_{L̇⁺→JẊ} − (M_a/K_a)J̇Ẋ − (N_a/K_a)JẊ) − VẊ − G`
    /// with `c_i = (1 − φ)(K_t/K_a)(K_b 2πn/p)/R + N_a/K_a` of leg i's motor; then
    /// `Ẋ⁺ = Ẋ + hẌ`, `X⁺ = X + hẊ⁺`, `I⁺ = I_ss + (I − I_ss)e^{−a}`.
    /// `start`: `s` is the state the outputs were shown for, whose envelope is checked, with
    /// the step's matrix factorised there ([`StepCache::derive`]). `statics`: the screw
    /// friction's stuck test's `J⁻ᵀ(VẊ + G)` at `terms` if solved already (`None`: not yet),
    /// kept for the steps after while the terms stay.
    pub(super) fn exponential_step(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        voltage_v: &[f64; 6],
        h: f64,
        (start, statics): (Option<&StepFactor>, &mut Option<[f64; 6]>),
    ) -> Result<State, DivergenceReason> {
        let legs = self.model.leg_actuators();
        // R is the same on every leg.
        let resistance_ohm = self.model.actuator().resistance_ohm;
        if start.is_none() {
            check_envelope(self.envelope_m, terms)?;
        }
        let CurrentDecay {
            decay,
            phi,
            time_constant_s: tau,
            leg_mass_kg: leg_mass,
            ..
        } = self.current_decay;
        let driven = self.driven();
        let backlash = self.options.backlash.is_on();
        // With backlash the step's forces are `LegDrive`'s.
        let mut leg_force = [0.0; 6];
        if !backlash {
            for (i, a) in legs.iter().enumerate() {
                let k = a.force_per_current_n_per_a;
                let electrical = if driven {
                    k * ((1.0 - phi)
                        * (voltage_v[i] - a.back_emf_v_s_per_m * terms.leg_rate_m_s[i])
                        / a.resistance_ohm
                        + phi * s.shown.current_a[i])
                } else {
                    0.0
                };
                leg_force[i] = electrical
                    - a.reflected_mass_kg * terms.jacobian_dot_times_rate[i]
                    - a.reflected_damping_n_s_per_m * terms.leg_rate_m_s[i];
            }
        }
        let mut next = s.clone();
        let limits = driven && self.options.driver.limits_current();
        let mut limited_steady = [0.0; 6];
        // With a current limit, every leg's steady current as the limit found it.
        let mut free_steady = None;
        // Without a leg limited at the start, the step is made at the commanded voltages first;
        // the limit's rounds, whose first round is that step, run only if it passes the limit.
        let mut leg_rate_next = [0.0; 6];
        let mut limit_rounds = limits && s.limited.limiting.contains(&true);
        if !limit_rounds {
            let drive;
            let forces = if backlash {
                drive = self.backlash_drive(s, voltage_v);
                StepForces::Backlash(&drive)
            } else {
                StepForces::Rigid(&leg_force, &leg_mass)
            };
            leg_rate_next =
                self.end_of_step_rate(s, terms, forces, (start, &mut *statics), &mut next)?;
            if limits {
                let motor_rate = if backlash {
                    &next.backlash.motor_rate_m_s
                } else {
                    &leg_rate_next
                };
                free_steady = self.steady_currents_within_limit(s, voltage_v, motor_rate);
                limit_rounds = free_steady.is_none();
                next.limited.voltage_v = *voltage_v;
            }
        }
        if limit_rounds {
            let step = self.rate_with_current_limit(
                s,
                terms,
                (&leg_force, voltage_v),
                (start, statics),
                &mut next,
            )?;
            leg_rate_next = step.leg_rate;
            limited_steady = step.steady_a;
            free_steady = Some(step.free_steady_a);
        }
        for i in 0..6 {
            next.shown.pose[i] = s.shown.pose[i] + h * next.shown.pose_rate[i];
        }
        // The back-EMF and the motor's viscous friction follow the motor side.
        let motor_rate_next = if backlash {
            &next.backlash.motor_rate_m_s
        } else {
            &leg_rate_next
        };
        let mut mean_current = [0.0; 6];
        let mut copper_integral_a2_s = 0.0;
        let limit = &self.options.driver.current_limit_a;
        let applied = if limits {
            next.limited.voltage_v
        } else {
            *voltage_v
        };
        for (i, a) in legs.iter().enumerate() {
            if driven {
                let limiting = next.limited.limiting[i];
                let steady = match free_steady {
                    _ if limiting => limited_steady[i],
                    Some(free) => free[i],
                    None => steady_current_a(a, applied[i], motor_rate_next[i]),
                };
                let excess = s.shown.current_a[i] - steady;
                mean_current[i] = steady + phi * excess;
                next.shown.current_a[i] = if limiting {
                    limit[i].copysign(steady)
                } else {
                    steady + excess * decay
                };
                // ∫(I_ss + Δe^{−t/τ})² dt over [0, h], exactly.
                copper_integral_a2_s += steady * steady * h
                    + 2.0 * steady * excess * tau * (1.0 - decay)
                    + excess * excess * 0.5 * tau * (1.0 - decay * decay);
            }
        }
        let flows = self.power_flows(&applied, &mean_current, motor_rate_next);
        next.energy[0] += h * flows[0];
        next.energy[1] += resistance_ohm * copper_integral_a2_s;
        next.energy[2] += h * flows[2];
        next.energy[3] += h * flows[3];
        if self.options.screw_friction.is_on() {
            // With backlash the friction acts on the motor side.
            next.energy[4] -= h * crate::linalg::dot6(&next.friction_force_n, motor_rate_next);
        }
        Ok(next)
    }

    /// The end-of-step leg rates `L̇⁺` of a step with `forces`, its `Ẋ⁺`, friction forces and
    /// backlash contacts written into `next`: with [`Backlash`] [`StepSetup::rate_with_backlash`]'s,
    /// with [`ScrewFriction`] [`StepSetup::rate_with_friction`]'s, else
    /// [`StepSetup::frictionless_rate`]'s.
    pub(super) fn end_of_step_rate(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        forces: StepForces,
        (start, statics): (Option<&StepFactor>, &mut Option<[f64; 6]>),
        next: &mut State,
    ) -> Result<[f64; 6], DivergenceReason> {
        let h = self.plant_step_s;
        match forces {
            StepForces::Backlash(drive) => {
                self.rate_with_backlash(s, terms, drive, h, (start, statics), next)
            }
            StepForces::Rigid(force, mass) if self.options.screw_friction.is_on() => {
                self.rate_with_friction(s, terms, (force, mass), h, (start, statics), next)
            }
            StepForces::Rigid(force, mass) => {
                let leg_rate;
                (next.shown.pose_rate, leg_rate) =
                    self.frictionless_rate(s, terms, (force, mass), h, start)?;
                Ok(leg_rate)
            }
        }
    }

    /// The step's matrix for the leg masses `mass`: `start`'s factorisation if it was made with
    /// them, else `mass`'s factorised into `local` (left as it is in the first case).
    pub(super) fn factor_for<'a>(
        &self,
        terms: &DynamicsTerms,
        start: Option<&'a StepFactor>,
        mass: &[f64; 6],
        local: &'a mut Option<Ldlt6>,
    ) -> Result<&'a Ldlt6, DivergenceReason> {
        match start {
            Some(start) if start.leg_mass_kg == *mass => start.result(),
            _ => {
                let local = local.insert(Ldlt6::ZERO);
                let [positive_definite] =
                    self.model.factor_loaded_mass(terms, [mass], [&mut *local]);
                if positive_definite {
                    Ok(&*local)
                } else {
                    Err(SingularMatrix)
                }
            }
        }
        .map_err(|_| DivergenceReason::SingularMassMatrix)
    }

    /// The end-of-step rate without friction or backlash: `Ẋ⁺ = Ẋ + hẌ` with `Ẍ` solved in the
    /// step's matrix of the leg masses `leg_mass` (`start`'s factorisation when given) for the
    /// leg forces `leg_force`, and `L̇⁺ = J·Ẋ⁺`.
    pub(super) fn frictionless_rate(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        (leg_force, leg_mass): (&[f64; 6], &[f64; 6]),
        h: f64,
        start: Option<&StepFactor>,
    ) -> Result<([f64; 6], [f64; 6]), DivergenceReason> {
        let acceleration = match start {
            Some(factor) => factor
                .result()
                .map(|factor| self.model.solve_factored(terms, factor, leg_force)),
            None => self.model.solve_acceleration(terms, leg_force, leg_mass),
        }
        .map_err(|_| DivergenceReason::SingularMassMatrix)?;
        let rate: [f64; 6] = std::array::from_fn(|i| s.shown.pose_rate[i] + h * acceleration[i]);
        Ok((rate, mat6_vec(&terms.jacobian, &rate)))
    }
}
