//! Divergence: why an integration was stopped ([`DivergenceReason`]), the checks of each
//! state the integration reaches, and the error that names what to change.

use serde::Serialize;

use super::setup::StepSetup;
use super::state::State;
use super::PlantError;

/// Bound on |ẋ|, |ẏ|, |ż|, m/s.
const LINEAR_SPEED_BOUND_M_S: f64 = 100.0;
/// Bound on the Euler-angle rates, rad/s.
const ANGULAR_RATE_BOUND_RAD_S: f64 = 1000.0;

/// Why the integration was stopped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum DivergenceReason {
    /// A state variable became NaN or infinite.
    NonFiniteState,
    /// A motor current beyond ten times the stall current at the supply voltage.
    CurrentBeyondBound {
        /// Leg index.
        leg: usize,
        /// Current, A.
        current_a: f64,
        /// Bound, A.
        bound_a: f64,
    },
    /// A platform speed beyond a physically absurd bound.
    LinearSpeedBeyondBound {
        /// |velocity component|, m/s.
        speed_m_s: f64,
        /// Bound, m/s.
        bound_m_s: f64,
    },
    /// An Euler-angle rate beyond a physically absurd bound.
    AngularRateBeyondBound {
        /// |rate|, rad/s.
        rate_rad_s: f64,
        /// Bound, rad/s.
        bound_rad_s: f64,
    },
    /// A leg far outside its stroke (one stroke span beyond either end).
    LegOutsideEnvelope {
        /// Leg index.
        leg: usize,
        /// Length, m.
        length_m: f64,
        /// Envelope minimum, m.
        min_m: f64,
        /// Envelope maximum, m.
        max_m: f64,
    },
    /// A platform joint at or below the base joint plane (the platform went through the base).
    JointBelowBase {
        /// Leg index.
        leg: usize,
    },
    /// `M + (M_a/K_a)JᵀJ` is not positive definite (e.g. pitch at ±90°).
    SingularMassMatrix,
    /// The Jacobian is singular: the legs cannot hold the platform.
    SingularJacobian,
}

impl std::fmt::Display for DivergenceReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DivergenceReason::NonFiniteState => write!(f, "the state became NaN or infinite"),
            DivergenceReason::CurrentBeyondBound {
                leg,
                current_a,
                bound_a,
            } => write!(
                f,
                "the current of leg {} reached {current_a:.3e} A (bound {bound_a:.1} A)",
                leg + 1
            ),
            DivergenceReason::LinearSpeedBeyondBound {
                speed_m_s,
                bound_m_s,
            } => write!(
                f,
                "the platform speed reached {speed_m_s:.3e} m/s (bound {bound_m_s} m/s)"
            ),
            DivergenceReason::AngularRateBeyondBound {
                rate_rad_s,
                bound_rad_s,
            } => write!(
                f,
                "an Euler-angle rate reached {rate_rad_s:.3e} rad/s (bound {bound_rad_s} rad/s)"
            ),
            DivergenceReason::LegOutsideEnvelope {
                leg,
                length_m,
                min_m,
                max_m,
            } => write!(
                f,
                "leg {} reached {length_m:.4} m, outside the envelope [{min_m:.4}, {max_m:.4}] m",
                leg + 1
            ),
            DivergenceReason::JointBelowBase { leg } => write!(
                f,
                "the platform joint of leg {} reached the base joint plane",
                leg + 1
            ),
            DivergenceReason::SingularMassMatrix => {
                write!(f, "the mass matrix became singular (pitch near ±90°?)")
            }
            DivergenceReason::SingularJacobian => {
                write!(f, "the Jacobian became singular (a kinematic singularity)")
            }
        }
    }
}

impl StepSetup {
    /// Whether `s` is finite and within the bounds on current, speed and Euler-angle rate.
    pub(super) fn check_state(&self, s: &State) -> Result<(), DivergenceReason> {
        let finite = |values: &[f64]| values.iter().all(|v| v.is_finite());
        let shown = &s.shown;
        if !(finite(&shown.pose)
            && finite(&shown.pose_rate)
            && finite(&shown.current_a)
            && finite(&s.energy))
        {
            return Err(DivergenceReason::NonFiniteState);
        }
        for (leg, &current_a) in shown.current_a.iter().enumerate() {
            if current_a.abs() > self.current_bound_a {
                return Err(DivergenceReason::CurrentBeyondBound {
                    leg,
                    current_a,
                    bound_a: self.current_bound_a,
                });
            }
        }
        for &speed in &shown.pose_rate[..3] {
            if speed.abs() > LINEAR_SPEED_BOUND_M_S {
                return Err(DivergenceReason::LinearSpeedBeyondBound {
                    speed_m_s: speed.abs(),
                    bound_m_s: LINEAR_SPEED_BOUND_M_S,
                });
            }
        }
        for &rate in &shown.pose_rate[3..] {
            if rate.abs() > ANGULAR_RATE_BOUND_RAD_S {
                return Err(DivergenceReason::AngularRateBeyondBound {
                    rate_rad_s: rate.abs(),
                    bound_rad_s: ANGULAR_RATE_BOUND_RAD_S,
                });
            }
        }
        Ok(())
    }

    /// The error for `reason` at `s`, with the advice that fits the integrator.
    pub(super) fn diverged(&self, reason: DivergenceReason, s: &State) -> PlantError {
        let tau_s = self.model.actuator().electrical_time_constant_s();
        let h = self.plant_step_s;
        let integrator_advice = match self.integrator.stability_limit_in_time_constants() {
            Some(factor) => {
                let limit = if factor == 2.0 {
                    "2L/R".to_string()
                } else {
                    format!("{factor}·L/R")
                };
                format!(
                    "{} is stable only for h < {limit} = {:.3} ms; use exponential or a smaller \
                     plant_step",
                    self.integrator,
                    factor * tau_s * 1e3
                )
            }
            None => "exponential is stable at large steps, so check the commanded voltages and \
                     the controller; a smaller plant_step resolves fast motion better"
                .to_string(),
        };
        let advice = match reason {
            DivergenceReason::LegOutsideEnvelope { .. }
            | DivergenceReason::JointBelowBase { .. }
            | DivergenceReason::SingularMassMatrix
            | DivergenceReason::SingularJacobian => format!(
                "the platform left its workspace or reached a singular pose; check the commanded \
                 voltages and the controller (if the motion is not physical: {integrator_advice})"
            ),
            _ => integrator_advice,
        };
        PlantError::Diverged {
            t_s: s.shown.t_s,
            state: Box::new(s.shown.clone()),
            reason,
            integrator: self.integrator,
            plant_step_s: h,
            advice,
        }
    }
}
