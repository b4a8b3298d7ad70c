//! What the plant derives from (model, state): `Model::terms` at the state, the exponential
//! step's factorised matrix, the outputs (eqs. 5, 7, 14) and the stored energies. The next
//! controller period starts from it; a period writes the cache of the state it reaches into
//! a second one, which the plant keeps together with that state only if the whole period
//! succeeds.

use super::setup::StepSetup;
use super::state::State;
use super::{DivergenceReason, PlantOutputs};
use crate::backlash::BacklashSensor;
use crate::dynamics::DynamicsTerms;
use crate::integrator::Integrator;
use crate::linalg::{lu_singular6, mat6_vec, Ldlt6, SingularMatrix};

/// Eq. 19's pose acceleration `Ẍ` at a state and the `Φ` it was solved with.
type Eq19 = ([f64; 6], [f64; 6]);

/// The cache of one state `s`.
#[derive(Debug, Clone)]
pub(super) struct StepCache {
    /// `Model::terms` at `s` (a pure function of `(X, Ẋ)`): the next period's first plant step
    /// starts from it instead of evaluating it again.
    pub(super) terms: DynamicsTerms,
    /// `exponential` only: its step's matrix `M + Jᵀ·diag(leg_mass)·J` factorised at `terms`.
    /// The matrix does not depend on the voltages, so it is factorised together with eq. 19's
    /// at the outputs, and the next step only solves with it.
    pub(super) step_factor: StepFactor,
    /// The screw friction's stuck test's `J⁻ᵀ(VẊ + G)` at `terms`, once a plant step at rest
    /// has solved it (a platform held at rest keeps its terms, and this, from period to period).
    pub(super) held_statics: Option<[f64; 6]>,
    /// The outputs at `s`.
    pub(super) outputs: PlantOutputs,
    /// `[kinetic, potential, magnetic]` at `s`, J.
    pub(super) stored_j: [f64; 3],
}

/// [`StepCache`]'s `step_factor`: the factorisation, valid if the matrix is positive definite,
/// and the leg masses it was factorised with ([`StepSetup::step_leg_masses`]: the step's own,
/// or with a current limit those of the legs the last step limited).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StepFactor {
    pub(super) factor: Ldlt6,
    pub(super) positive_definite: bool,
    pub(super) leg_mass_kg: [f64; 6],
}

impl StepFactor {
    pub(super) fn result(&self) -> Result<&Ldlt6, SingularMatrix> {
        if self.positive_definite {
            Ok(&self.factor)
        } else {
            Err(SingularMatrix)
        }
    }
}

impl StepCache {
    /// The cache of `s` for `setup`, with `terms` = `Model::terms` at `s`.
    pub(super) fn new(
        setup: &StepSetup,
        s: &State,
        terms: DynamicsTerms,
    ) -> Result<StepCache, DivergenceReason> {
        let mut cache = StepCache {
            terms,
            step_factor: StepFactor {
                factor: Ldlt6::ZERO,
                positive_definite: false,
                leg_mass_kg: [0.0; 6],
            },
            held_statics: None,
            outputs: PlantOutputs {
                t_s: 0.0,
                pose: [0.0; 6],
                pose_rate: [0.0; 6],
                leg_length_m: [0.0; 6],
                leg_rate_m_s: [0.0; 6],
                measured_leg_length_m: [0.0; 6],
                current_a: [0.0; 6],
                actuator_force_n: [0.0; 6],
            },
            stored_j: [0.0; 3],
        };
        cache.derive(setup, s)?;
        Ok(cache)
    }

    /// Everything else from `self.terms` (= `Model::terms` at `s`), written in place: the
    /// checks of `s` (envelope, singular J, singular M), the step's factorised matrix, the
    /// outputs and the stored energies.
    pub(super) fn derive(&mut self, setup: &StepSetup, s: &State) -> Result<(), DivergenceReason> {
        let eq19 = self.output_dynamics(setup, s)?;
        self.write_outputs(setup, s, eq19.as_ref());
        Ok(())
    }

    /// The checks of `s` (envelope, singular J, singular M) and its pose acceleration (eq. 19)
    /// with the Φ it was solved with, which the actuator force of eq. 14 needs. For
    /// `exponential`, the next step's matrix is factorised into `step_factor` together with
    /// eq. 19's (the same operations as one after the other, but their chains of dependent
    /// operations overlap). With [`Backlash`](crate::Backlash) the actuator forces are the
    /// contact forces and eq. 19 is not needed (`None`): only the step's matrix is factorised,
    /// and it is the one whose positive definiteness is checked.
    fn output_dynamics(
        &mut self,
        setup: &StepSetup,
        s: &State,
    ) -> Result<Option<Eq19>, DivergenceReason> {
        let (model, terms) = (&setup.model, &self.terms);
        check_envelope(setup.envelope_m, terms)?;
        if lu_singular6(&terms.jacobian) {
            return Err(DivergenceReason::SingularJacobian);
        }
        let singular_mass = |_| DivergenceReason::SingularMassMatrix;
        let current = &s.shown.current_a;
        if setup.integrator != Integrator::Exponential {
            return model
                .pose_acceleration_and_phi(terms, current)
                .map(Some)
                .map_err(singular_mass);
        }
        let step_leg_mass_kg = setup.step_leg_masses(&s.limited.limiting);
        let step_factor = &mut self.step_factor;
        step_factor.leg_mass_kg = step_leg_mass_kg;
        if setup.options.backlash.is_on() {
            let [step_positive_definite] =
                model.factor_loaded_mass(terms, [&step_leg_mass_kg], [&mut step_factor.factor]);
            step_factor.positive_definite = step_positive_definite;
            return if step_positive_definite {
                Ok(None)
            } else {
                Err(DivergenceReason::SingularMassMatrix)
            };
        }
        let eq19_leg_mass = [model.actuator().reflected_mass_kg; 6];
        let mut eq19 = Ldlt6::ZERO;
        let [eq19_positive_definite, step_positive_definite] = model.factor_loaded_mass(
            terms,
            [&eq19_leg_mass, &step_leg_mass_kg],
            [&mut eq19, &mut step_factor.factor],
        );
        step_factor.positive_definite = step_positive_definite;
        if !eq19_positive_definite {
            return Err(DivergenceReason::SingularMassMatrix);
        }
        let phi = model.leg_force_without_acceleration(terms, current);
        Ok(Some((model.solve_factored(terms, &eq19, &phi), phi)))
    }

    /// Writes the outputs and `[kinetic, potential, magnetic]` energies at `s` (`self.terms` =
    /// `Model::terms` at `s`, `eq19` its eq. 19 acceleration and Φ, `None` with backlash).
    fn write_outputs(&mut self, setup: &StepSetup, s: &State, eq19: Option<&Eq19>) {
        let (model, backlash) = (&setup.model, &setup.options.backlash);
        let (terms, outputs) = (&self.terms, &mut self.outputs);
        outputs.t_s = s.shown.t_s;
        outputs.pose = s.shown.pose;
        outputs.pose_rate = s.shown.pose_rate;
        outputs.leg_length_m = terms.leg_length_m;
        outputs.leg_rate_m_s = terms.leg_rate_m_s;
        let backlash_on = backlash.is_on();
        for (i, (m, &l)) in outputs
            .measured_leg_length_m
            .iter_mut()
            .zip(terms.leg_length_m.iter())
            .enumerate()
        {
            // An encoder on the motor reads, with backlash, the nut position `L − d`, zeroed at
            // the start (`d = −b/2`); a scale on the leg reads `L`.
            let sensed = if backlash_on && backlash.sensor == BacklashSensor::Motor {
                l - (s.backlash.gap_m[i] + 0.5 * backlash.width_m[i])
            } else {
                l
            };
            *m = model.measured_leg_length_m(sensed);
        }
        outputs.current_a = s.shown.current_a;
        // `eq19` is `None` exactly with backlash, which needs the exponential integrator.
        let rotor_rate = match eq19 {
            Some((acceleration, phi)) => {
                outputs.actuator_force_n =
                    model.actuator_force_from_phi_n(terms, phi, acceleration);
                &terms.leg_rate_m_s
            }
            None => {
                outputs.actuator_force_n = s.backlash.contact_force_n;
                &s.backlash.motor_rate_m_s
            }
        };
        let rigid_j = 0.5
            * crate::linalg::dot6(
                &s.shown.pose_rate,
                &mat6_vec(&terms.mass, &s.shown.pose_rate),
            );
        let inductance = model.actuator().inductance_h;
        self.stored_j = [
            rigid_j + model.rotor_kinetic_energy_j(rotor_rate),
            model.potential_energy_from_legs_j(
                s.shown.pose[2],
                &terms.leg_length_m,
                &terms.leg_unit,
            ),
            0.5 * inductance * s.shown.current_a.iter().map(|i| i * i).sum::<f64>(),
        ];
    }
}

/// Legs within one stroke span of their stroke (`envelope_m`), platform joints above the base
/// joints.
pub(super) fn check_envelope(
    envelope_m: (f64, f64),
    terms: &DynamicsTerms,
) -> Result<(), DivergenceReason> {
    let (min_m, max_m) = envelope_m;
    for (leg, (&length_m, unit)) in terms
        .leg_length_m
        .iter()
        .zip(terms.leg_unit.iter())
        .enumerate()
    {
        if !(length_m >= min_m && length_m <= max_m) {
            return Err(DivergenceReason::LegOutsideEnvelope {
                leg,
                length_m,
                min_m,
                max_m,
            });
        }
        if unit[2].is_nan() || unit[2] <= 0.0 {
            return Err(DivergenceReason::JointBelowBase { leg });
        }
    }
    Ok(())
}
