//! Backlash in the exponential step: the end-of-step rate with a dead band between each leg's
//! motor side and leg side, the engaged set found by rounds, the impact losses, and screw
//! friction on the motor side of the band.

use super::cache::StepFactor;
use super::setup::StepSetup;
use super::state::State;
use super::DivergenceReason;
use crate::dynamics::DynamicsTerms;
use crate::friction::solve_friction;
use crate::linalg::{mat6_vec, Ldlt6};

/// The electrical drive of each leg over one exponential step, as [`StepSetup::rate_with_backlash`]
/// takes it: the force the current pushes the motor side with, `electrical` (N, without the
/// back-EMF term), the damping on the motor side's end-of-step rate, `damping` (N·s/m: the
/// back-EMF's `(1 − φ)(K_t/K_a)(K_b 2πn/p)/R`, none for a leg held at the current limit, plus
/// `N_a/K_a`), and the motor side's mass with it, `mass = M_a/K_a + h·damping` (kg).
pub(super) struct LegDrive {
    pub(super) electrical: [f64; 6],
    pub(super) damping: [f64; 6],
    pub(super) mass: [f64; 6],
}

/// Rounds of [`StepSetup::rate_with_backlash`]'s engaged-set search.
const BACKLASH_ROUNDS: usize = 8;

/// A step's `(Ẋ⁺, L̇⁺ = J·Ẋ⁺)`.
type RateAndLegRate = ([f64; 6], [f64; 6]);

impl StepSetup {
    /// [`LegDrive`] at the voltages `voltage_v` (no current limit):
    /// `F_i = (K_t/K_a)((1 − φ)V_i/R + φI_i)`, `c_i`, `M_a/K_a + h·c_i`.
    pub(super) fn backlash_drive(&self, s: &State, voltage_v: &[f64; 6]) -> LegDrive {
        let phi = self.current_decay.phi;
        let mut drive = LegDrive {
            electrical: [0.0; 6],
            damping: self.current_decay.leg_damping_n_s_per_m,
            mass: self.current_decay.leg_mass_kg,
        };
        if self.driven() {
            for (i, a) in self.model.leg_actuators().iter().enumerate() {
                drive.electrical[i] = a.force_per_current_n_per_a
                    * ((1.0 - phi) * voltage_v[i] / a.resistance_ohm + phi * s.shown.current_a[i]);
            }
        }
        drive
    }

    /// The exponential step's `L̇⁺` with [`Backlash`] (see `src/backlash.rs`); its `Ẋ⁺`, the
    /// contacts at the end of the step and, with [`ScrewFriction`], its forces `λ` are written
    /// into `next` (whose contacts the step replaces). Per leg `i`, with the
    /// drive `F_i`, `c_i` and `μ_i = M_a/K_a + h·c_i` of [`LegDrive`]:
    /// - a free leg (inside the band) passes no force; its motor side moves on its own,
    ///   `μ_i·u⁺ = (M_a/K_a)·u + h·(F_i + λ_i)`, and its gap by `d⁺ = d + h(L̇⁺ − u⁺)`;
    /// - an engaged leg moves its motor with it (`u⁺ = L̇⁺`): it adds `μ_i` to the step's
    ///   matrix like a rigid leg and the force
    ///   `F_i + λ_i − c_i·L̇ − (M_a/K_a)J̇Ẋ + (M_a/K_a)(u − L̇)/h` (the last term is the motor's
    ///   momentum when it engages; zero while it stays engaged).
    ///
    /// The screw–nut friction `λ_i` acts on the motor side, against its rate `u` (the screw
    /// turning in the nut), with the Stribeck bound at the start-of-step `u`: for a fixed engaged
    /// set the motor rates are linear in `λ`, `u⁺ = u⁺_free + W·λ`, `W = h·J_E·A⁻¹·J_Eᵀ` on the
    /// engaged legs and `h/μ_i` on the diagonal of the free ones (decoupled), and `λ` is the
    /// box-constrained solution of [`solve_friction`]. At rest with every leg engaged and held
    /// (`λ = J⁻ᵀ(VẊ + G) − force` within every static level; `statics` caches `J⁻ᵀ(VẊ + G)`),
    /// nothing is solved and `Ẋ⁺ = 0`; every leg engaged and stuck gives `Ẋ⁺ = 0` exactly too,
    /// and a free leg's stuck motor `u⁺ = 0`.
    ///
    /// The engaged set is found by rounds: a free leg whose gap would leave the band engages at
    /// that end (the gap is set to the end: the motor side's position moves by less than
    /// `h·|L̇ − u|`), an engaged leg whose contact force pulls is released. At most
    /// [`BACKLASH_ROUNDS`] rounds. Each engagement books the Carnot loss `½·m_eff·(L̇ − u)²`,
    /// `1/m_eff = 1/(M_a/K_a) + w`, `w = q/(1 − μ_i q)` the leg side's compliance along the leg
    /// without its own motor (`q = J_i A⁻¹ J_iᵀ` with the step's matrix `A`, Sherman–Morrison).
    pub(super) fn rate_with_backlash(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        drive: &LegDrive,
        h: f64,
        (start, statics): (Option<&StepFactor>, &mut Option<[f64; 6]>),
        next: &mut State,
    ) -> Result<[f64; 6], DivergenceReason> {
        let width = &self.options.backlash.width_m;
        let legs = self.model.leg_actuators();
        let friction = &self.options.screw_friction;
        let old = &s.backlash;
        let leg_rate = &terms.leg_rate_m_s;
        let mut motor_rate = old.motor_rate_m_s;
        for i in 0..6 {
            if old.side[i] != 0.0 {
                motor_rate[i] = leg_rate[i];
            }
        }
        let bound = friction.bounds_n(&motor_rate);
        next.backlash = *old;
        if old.side.iter().all(|&x| x != 0.0) {
            if let Some(leg_rate_next) =
                self.rate_staying_engaged(s, terms, drive, (h, &bound), (start, statics), next)?
            {
                return Ok(leg_rate_next);
            }
        }
        let inv_h = 1.0 / h;
        let mut side = old.side;
        let mut factor = None;
        let mut leg_rate_next = *leg_rate;
        for _ in 0..BACKLASH_ROUNDS {
            let mut force = [0.0; 6];
            let mut mass = [0.0; 6];
            for (i, a) in legs.iter().enumerate() {
                if side[i] != 0.0 {
                    let m = a.reflected_mass_kg;
                    force[i] = drive.electrical[i]
                        - drive.damping[i] * leg_rate[i]
                        - m * terms.jacobian_dot_times_rate[i]
                        + m * (motor_rate[i] - leg_rate[i]) * inv_h;
                    mass[i] = drive.mass[i];
                }
            }
            let engaged = side.iter().all(|&x| x != 0.0);
            let rigid = engaged && motor_rate == *leg_rate;
            let held = if rigid {
                self.held_by_friction(s, terms, &force, &bound, statics)?
            } else {
                None
            };
            let (acceleration, lambda) = match held {
                Some(held) => {
                    next.shown.pose_rate = [0.0; 6];
                    ([0.0; 6], held)
                }
                _ => {
                    let factor =
                        self.factor_for(terms, start.filter(|_| rigid), &mass, &mut factor)?;
                    let BacklashFriction {
                        acceleration,
                        lambda,
                        all_stuck,
                        ..
                    } = if friction.is_on() {
                        self.backlash_friction(
                            s,
                            terms,
                            (&side, &motor_rate, &bound),
                            drive,
                            (factor, &force),
                            h,
                        )
                    } else {
                        BacklashFriction::none(self.model.solve_factored(terms, factor, &force))
                    };
                    if engaged && all_stuck {
                        next.shown.pose_rate = [0.0; 6];
                    } else {
                        for i in 0..6 {
                            next.shown.pose_rate[i] = s.shown.pose_rate[i] + h * acceleration[i];
                        }
                    }
                    (acceleration, lambda)
                }
            };
            next.friction_force_n = lambda;
            leg_rate_next = mat6_vec(&terms.jacobian, &next.shown.pose_rate);
            let leg_acceleration = mat6_vec(&terms.jacobian, &acceleration);
            let mut changed = false;
            // Every leg's entries are written below (the impact losses stay `old`'s).
            let contacts = &mut next.backlash;
            for (i, a) in legs.iter().enumerate() {
                let half = 0.5 * width[i];
                if side[i] != 0.0 {
                    let mut contact = force[i] - mass[i] * leg_acceleration[i];
                    if friction.is_on() {
                        contact += lambda[i];
                    }
                    contacts.contact_force_n[i] = contact;
                    contacts.motor_rate_m_s[i] = leg_rate_next[i];
                    contacts.gap_m[i] = side[i] * half;
                    contacts.side[i] = side[i];
                    if width[i] > 0.0 && side[i] * contact > 0.0 {
                        side[i] = 0.0;
                        changed = true;
                    }
                } else {
                    let u = if !friction.is_on() {
                        (a.reflected_mass_kg * motor_rate[i] + h * drive.electrical[i])
                            / drive.mass[i]
                    } else if bound[i] > 0.0 && lambda[i].abs() < bound[i] {
                        0.0
                    } else {
                        (a.reflected_mass_kg * motor_rate[i]
                            + h * (drive.electrical[i] + lambda[i]))
                            / drive.mass[i]
                    };
                    let gap = old.gap_m[i] + h * (leg_rate_next[i] - u);
                    contacts.contact_force_n[i] = 0.0;
                    contacts.motor_rate_m_s[i] = u;
                    contacts.gap_m[i] = gap.clamp(-half, half);
                    contacts.side[i] = 0.0;
                    if gap.abs() > half {
                        side[i] = gap.signum();
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        for (i, a) in legs.iter().enumerate() {
            let closing = leg_rate[i] - old.motor_rate_m_s[i];
            if old.side[i] == 0.0 && next.backlash.side[i] != 0.0 && closing != 0.0 {
                // `factor` holds the step's matrix whenever a leg engages with a closing speed
                // (the step is not `rigid`).
                let Some(factor) = &factor else { continue };
                let column = factor.solve(&terms.jacobian[i]);
                let q = crate::linalg::dot6(&terms.jacobian[i], &column);
                let w = q / (1.0 - drive.mass[i] * q);
                let effective_mass = 1.0 / (1.0 / a.reflected_mass_kg + w);
                next.backlash.impact_loss_j += 0.5 * effective_mass * closing * closing;
            }
        }
        Ok(leg_rate_next)
    }

    /// [`StepSetup::rate_with_backlash`]'s first round when every leg starts engaged (the step
    /// is rigid: `u = L̇`, the momentum term and the impact losses vanish): the rigid step's
    /// matrix with the masses `μ_i`, the forces `F_i + λ_i − c_i·L̇ − (M_a/K_a)J̇Ẋ` (`bound`: the
    /// Stribeck levels at `L̇`): `L̇⁺` with `Ẋ⁺`, the contacts and `λ` written into `next` (whose
    /// contacts are the start's), or `None` when a contact force pulls (a leg is released and
    /// the rounds take over; `next`'s contacts are then partly written).
    fn rate_staying_engaged(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        drive: &LegDrive,
        (h, bound): (f64, &[f64; 6]),
        (start, statics): (Option<&StepFactor>, &mut Option<[f64; 6]>),
        next: &mut State,
    ) -> Result<Option<[f64; 6]>, DivergenceReason> {
        let old = &s.backlash;
        let legs = self.model.leg_actuators();
        let leg_rate = &terms.leg_rate_m_s;
        let friction_on = self.options.screw_friction.is_on();
        let force: [f64; 6] = std::array::from_fn(|i| {
            drive.electrical[i]
                - drive.damping[i] * leg_rate[i]
                - legs[i].reflected_mass_kg * terms.jacobian_dot_times_rate[i]
        });
        let (rate, leg_rate_next, acceleration, lambda) =
            match self.held_by_friction(s, terms, &force, bound, statics)? {
                Some(held) => {
                    let rate = [0.0; 6];
                    (rate, mat6_vec(&terms.jacobian, &rate), [0.0; 6], held)
                }
                None => {
                    let mut local = None;
                    let factor = self.factor_for(terms, start, &drive.mass, &mut local)?;
                    let BacklashFriction {
                        acceleration,
                        lambda,
                        all_stuck,
                        slipping,
                    } = if friction_on {
                        self.backlash_friction(
                            s,
                            terms,
                            (&old.side, leg_rate, bound),
                            drive,
                            (factor, &force),
                            h,
                        )
                    } else {
                        BacklashFriction::none(self.model.solve_factored(terms, factor, &force))
                    };
                    let (rate, leg_rate_next) = slipping.unwrap_or_else(|| {
                        let rate = if all_stuck {
                            [0.0; 6]
                        } else {
                            std::array::from_fn(|k| s.shown.pose_rate[k] + h * acceleration[k])
                        };
                        (rate, mat6_vec(&terms.jacobian, &rate))
                    });
                    (rate, leg_rate_next, acceleration, lambda)
                }
            };
        let leg_acceleration = mat6_vec(&terms.jacobian, &acceleration);
        let width = &self.options.backlash.width_m;
        let contacts = &mut next.backlash;
        for i in 0..6 {
            let mut contact = force[i] - drive.mass[i] * leg_acceleration[i];
            if friction_on {
                contact += lambda[i];
            }
            if width[i] > 0.0 && old.side[i] * contact > 0.0 {
                return Ok(None);
            }
            contacts.contact_force_n[i] = contact;
            contacts.motor_rate_m_s[i] = leg_rate_next[i];
            contacts.gap_m[i] = old.side[i] * (0.5 * width[i]);
        }
        (next.shown.pose_rate, next.friction_force_n) = (rate, lambda);
        Ok(Some(leg_rate_next))
    }

    /// [`StepSetup::rate_with_backlash`]'s friction for one engaged set (`side`) and the step's
    /// matrix `factor` and forces `force` without it: the forces `λ` of [`solve_friction`] on
    /// the motor rates `u⁺ = u⁺_free + W·λ`, and the acceleration with them. Every leg slipping
    /// on in its direction (`λ_i = −μ_i·sign(u_i)` and `u⁺_i` keeps the sign of `u_i`) is tried
    /// first: it is then the solution, from one solve for `force + λ` (the box solver's path
    /// takes up to eight).
    pub(super) fn backlash_friction(
        &self,
        s: &State,
        terms: &DynamicsTerms,
        (side, motor_rate, bound): (&[f64; 6], &[f64; 6], &[f64; 6]),
        drive: &LegDrive,
        (factor, force): (&Ldlt6, &[f64; 6]),
        h: f64,
    ) -> BacklashFriction {
        let legs = self.model.leg_actuators();
        let free_motor_rate = |i: usize, lambda: f64| {
            (legs[i].reflected_mass_kg * motor_rate[i] + h * (drive.electrical[i] + lambda))
                / drive.mass[i]
        };
        let guess: [f64; 6] = std::array::from_fn(|i| {
            if bound[i] > 0.0 && motor_rate[i] != 0.0 {
                -bound[i] * motor_rate[i].signum()
            } else {
                0.0
            }
        });
        let slipping_force: [f64; 6] =
            std::array::from_fn(|i| force[i] + if side[i] != 0.0 { guess[i] } else { 0.0 });
        let slipping = self.model.solve_factored(terms, factor, &slipping_force);
        let rate: [f64; 6] = std::array::from_fn(|k| s.shown.pose_rate[k] + h * slipping[k]);
        let leg_rate = mat6_vec(&terms.jacobian, &rate);
        let slips_on = (0..6).all(|i| {
            let u = if side[i] != 0.0 {
                leg_rate[i]
            } else {
                free_motor_rate(i, guess[i])
            };
            bound[i] == 0.0 || u * motor_rate[i] > 0.0
        });
        if slips_on {
            return BacklashFriction {
                acceleration: slipping,
                lambda: guess,
                all_stuck: false,
                slipping: Some((rate, leg_rate)),
            };
        }
        let mut acceleration = self.model.solve_factored(terms, factor, force);
        // Column j of A⁻¹J_Eᵀ is A⁻¹ times row j of J.
        let mut columns = [[0.0; 6]; 6];
        for j in 0..6 {
            if side[j] != 0.0 && bound[j] > 0.0 {
                columns[j] = factor.solve(&terms.jacobian[j]);
            }
        }
        let rate_free: [f64; 6] =
            std::array::from_fn(|k| s.shown.pose_rate[k] + h * acceleration[k]);
        let leg_rate_free = mat6_vec(&terms.jacobian, &rate_free);
        let mut w = [[0.0; 6]; 6];
        let mut v_free = [0.0; 6];
        for i in 0..6 {
            if side[i] != 0.0 {
                v_free[i] = leg_rate_free[i];
                for j in 0..6 {
                    if side[j] != 0.0 {
                        w[i][j] = h * crate::linalg::dot6(&terms.jacobian[i], &columns[j]);
                    }
                }
            } else {
                v_free[i] = free_motor_rate(i, 0.0);
                w[i][i] = h / drive.mass[i];
            }
        }
        let (lambda, all_stuck) = solve_friction(&w, &v_free, bound, &s.friction_force_n);
        for j in 0..6 {
            if side[j] != 0.0 {
                for k in 0..6 {
                    acceleration[k] += columns[j][k] * lambda[j];
                }
            }
        }
        BacklashFriction {
            acceleration,
            lambda,
            all_stuck,
            slipping: None,
        }
    }
}

/// [`StepSetup::backlash_friction`]'s result: `Ẍ` with the friction forces `λ`, whether every
/// leg is stuck, and when every leg slips on, the step's `(Ẋ⁺, L̇⁺)`.
pub(super) struct BacklashFriction {
    acceleration: [f64; 6],
    lambda: [f64; 6],
    all_stuck: bool,
    slipping: Option<RateAndLegRate>,
}

impl BacklashFriction {
    /// Without screw friction: `acceleration` as solved.
    fn none(acceleration: [f64; 6]) -> BacklashFriction {
        BacklashFriction {
            acceleration,
            lambda: [0.0; 6],
            all_stuck: false,
            slipping: None,
        }
    }
}
