//! The integration schemes a [`crate::Plant`] can use.

use serde::{Deserialize, Serialize};

/// How the plant advances one plant step `h`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// The paper's discrete model, eqs. (16)–(20): forward Euler on X, Ẋ and I (eq. 18).
    /// Stable only for `h < 2L/R`.
    Euler,
    /// Classical fourth-order Runge–Kutta on the full state (X, Ẋ, I): the "continuous-time"
    /// reference. Stable for `h` below about `2.8·L/R`.
    Rk4,
    /// The current treated exactly over the step (`I → I_ss + (I − I_ss)·e^{−hR/L}`), the
    /// mechanics by semi-implicit Euler with the back-EMF damping implicit. Stable for `h ≫ L/R`.
    Exponential,
}

impl Integrator {
    /// All integrators.
    pub const ALL: [Integrator; 3] = [Integrator::Euler, Integrator::Rk4, Integrator::Exponential];

    /// The lowercase name used in YAML and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
            Integrator::Exponential => "exponential",
        }
    }

    /// The largest stable plant step as a multiple of the electrical time constant `L/R`:
    /// forward Euler `|1 − h/τ| < 1` gives 2; RK4's real-axis stability limit is 2.785.
    /// `None`: no such limit from the electrical pole.
    pub fn stability_limit_in_time_constants(self) -> Option<f64> {
        match self {
            Integrator::Euler => Some(2.0),
            Integrator::Rk4 => Some(2.785),
            Integrator::Exponential => None,
        }
    }
}

impl std::fmt::Display for Integrator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An integrator name that is not one of `euler`, `rk4`, `exponential`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown integrator `{0}`; expected one of: euler (the paper's eqs. 16-20), rk4 (reference), exponential (stable at large steps)")]
pub struct UnknownIntegrator(pub String);

impl std::str::FromStr for Integrator {
    type Err = UnknownIntegrator;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Integrator::ALL
            .into_iter()
            .find(|i| i.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| UnknownIntegrator(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_serialise_lowercase() {
        for integrator in Integrator::ALL {
            assert_eq!(integrator.name().parse::<Integrator>(), Ok(integrator));
            let json = serde_json::to_string(&integrator).unwrap();
            assert_eq!(json, format!("\"{}\"", integrator.name()));
            let back: Integrator = serde_json::from_str(&json).unwrap();
            assert_eq!(back, integrator);
        }
        let err = "rk45".parse::<Integrator>().unwrap_err();
        let message = err.to_string();
        assert!(
            message.contains("rk45") && message.contains("exponential"),
            "{message}"
        );
    }
}
