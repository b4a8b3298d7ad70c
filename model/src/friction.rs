//! Dry friction in each leg's screw–nut contact: a Coulomb level with a Stribeck curve and
//! stiction, applied as a force along the leg (like the reflected viscous friction `N_a/K_a`).
//!
//! Per plant step the friction forces `λ` are the solution of a box-constrained linear
//! complementarity problem in the legs' end-of-step rates `v⁺ = v_free + W·λ` (`W` the step's
//! compliance along the legs, symmetric positive definite): for each leg either `v⁺_i = 0` and
//! `|λ_i| ≤ μ_i` (stick), or `λ_i = −μ_i·sign(v⁺_i)` (slip). The bound `μ_i` is the Stribeck
//! level at the leg's rate at the start of the step, so a leg at rest is held up to its static
//! level `F_s`. This is the minimiser of the strictly convex `½λᵀWλ + λᵀv_free` over the box,
//! so it exists and is unique: a stuck leg stays exactly at rest, without chattering, for any
//! plant step.

use crate::linalg::Mat6;

/// Screw–nut friction of each leg (index 0..6), forces along the leg axis, N.
/// `F(v) = F_c + (F_s − F_c)·exp(−(v/v_s)²)` while slipping, `|F| ≤ F_s` while stuck.
/// All zero (the default) is no friction; a leg with `static_n = 0` has none.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ScrewFriction {
    /// Coulomb (kinetic) level `F_c`, N.
    pub coulomb_n: [f64; 6],
    /// Static (breakaway) level `F_s ≥ F_c`, N.
    pub static_n: [f64; 6],
    /// Stribeck velocity `v_s`, m/s; must be positive where `F_s > F_c`.
    pub stribeck_velocity_m_s: [f64; 6],
}

/// A [`ScrewFriction`] value is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("screw friction of leg {}: `{field}` must be {requirement}, got {value}", .leg + 1)]
pub struct ScrewFrictionError {
    /// Leg index.
    pub leg: usize,
    /// The field (`coulomb_n`, `static_n`, `stribeck_velocity_m_s`).
    pub field: &'static str,
    /// What it must be.
    pub requirement: &'static str,
    /// The value given.
    pub value: f64,
}

/// A stuck leg's end-of-step rate after a successful solve is below this, m/s (rounding).
pub const STICK_VELOCITY_TOLERANCE_M_S: f64 = 1e-12;
/// `(v/v_s)²` beyond which the Stribeck term `exp(−(v/v_s)²)` (< 4.3e-18) is left out.
const STRIBECK_EXPONENT_CUTOFF: f64 = 40.0;
/// `√40·(1 + 10⁻⁹)`: a rate above this many Stribeck velocities is past the cutoff.
const CUTOFF_SPEED_PER_STRIBECK_VELOCITY: f64 = 6.324_555_326_661_315;
/// Projected Gauss–Seidel sweeps between attempts to solve the stick set exactly.
const SWEEPS_PER_ROUND: usize = 4;
/// Attempts before the projected Gauss–Seidel result is taken as it is.
const MAX_ROUNDS: usize = 12;

impl ScrewFriction {
    /// Whether any leg has friction.
    pub fn is_on(&self) -> bool {
        self.static_n.iter().any(|&f| f > 0.0)
    }

    /// Checks every level: finite, `0 ≤ F_c ≤ F_s`, `v_s > 0` where `F_s > F_c`.
    pub fn validate(&self) -> Result<(), ScrewFrictionError> {
        for leg in 0..6 {
            let error = |field, requirement, value| ScrewFrictionError {
                leg,
                field,
                requirement,
                value,
            };
            let (c, s, v) = (
                self.coulomb_n[leg],
                self.static_n[leg],
                self.stribeck_velocity_m_s[leg],
            );
            if !(c.is_finite() && c >= 0.0) {
                return Err(error("coulomb_n", "finite and ≥ 0", c));
            }
            if !(s.is_finite() && s >= c) {
                return Err(error("static_n", "finite and ≥ coulomb_n", s));
            }
            if !(v.is_finite() && v >= 0.0) || (s > c && v <= 0.0) {
                return Err(error(
                    "stribeck_velocity_m_s",
                    "finite, and > 0 when static_n > coulomb_n",
                    v,
                ));
            }
        }
        Ok(())
    }

    /// The six legs' bounds on their friction force at the rates `v`: each leg's Stribeck level
    /// ([`ScrewFriction::level_n`]), 0 on a leg without friction, N.
    pub fn bounds_n(&self, v: &[f64; 6]) -> [f64; 6] {
        std::array::from_fn(|i| {
            if self.static_n[i] > 0.0 {
                self.level_n(i, v[i])
            } else {
                0.0
            }
        })
    }

    /// The Stribeck level `F_c + (F_s − F_c)·exp(−(v/v_s)²)` of `leg` at rate `v`, N; beyond
    /// `|v| = √40·v_s` the exponential (below 4.3e-18) is left out.
    pub fn level_n(&self, leg: usize, v: f64) -> f64 {
        let (c, s) = (self.coulomb_n[leg], self.static_n[leg]);
        let stribeck_velocity = self.stribeck_velocity_m_s[leg];
        // Past the cutoff without the division: the margin over √40 is far beyond rounding.
        if s == c || v.abs() > CUTOFF_SPEED_PER_STRIBECK_VELOCITY * stribeck_velocity {
            return c;
        }
        let x = v / stribeck_velocity;
        let exponent = x * x;
        if exponent > STRIBECK_EXPONENT_CUTOFF {
            return c;
        }
        c + (s - c) * (-exponent).exp()
    }
}

/// The friction forces `λ` of one plant step: `v⁺ = v_free + W·λ`, `|λ_i| ≤ bound_i`, and
/// `v⁺_i = 0` where `|λ_i| < bound_i`, `λ_i·v⁺_i ≤ 0` where `|λ_i| = bound_i`; legs with
/// `bound_i = 0` get `λ_i = 0`. Projected Gauss–Seidel from `start`, each few sweeps followed by
/// an exact solve of the stick set it found (accepted when it meets every condition, so a stuck
/// leg's `v⁺` is zero to rounding). Returns `λ` and whether every leg is stuck.
pub(crate) fn solve_friction(
    w: &Mat6,
    v_free: &[f64; 6],
    bound: &[f64; 6],
    start: &[f64; 6],
) -> ([f64; 6], bool) {
    let mut lambda = [0.0; 6];
    for i in 0..6 {
        lambda[i] = start[i].clamp(-bound[i], bound[i]);
    }
    for _ in 0..MAX_ROUNDS {
        for _ in 0..SWEEPS_PER_ROUND {
            for i in 0..6 {
                if bound[i] > 0.0 {
                    let v = v_free[i] + row_dot(&w[i], &lambda);
                    lambda[i] = (lambda[i] - v / w[i][i]).clamp(-bound[i], bound[i]);
                }
            }
        }
        if let Some(exact) = solve_stick_set(w, v_free, bound, &lambda) {
            return exact;
        }
    }
    let all_stuck = (0..6).all(|i| bound[i] > 0.0 && lambda[i].abs() < bound[i]);
    (lambda, all_stuck)
}

fn row_dot(row: &[f64; 6], x: &[f64; 6]) -> f64 {
    row.iter().zip(x).map(|(a, b)| a * b).sum()
}

/// Given `guess` (legs strictly inside their bound stick, legs at it slip), solves the stuck
/// legs' `λ` exactly from `v⁺ = 0` and returns it if every condition holds.
fn solve_stick_set(
    w: &Mat6,
    v_free: &[f64; 6],
    bound: &[f64; 6],
    guess: &[f64; 6],
) -> Option<([f64; 6], bool)> {
    let mut stuck = [0usize; 6];
    let mut n = 0;
    for i in 0..6 {
        if bound[i] > 0.0 && guess[i].abs() < bound[i] {
            stuck[n] = i;
            n += 1;
        }
    }
    let mut lambda = *guess;
    // W_SS·λ_S = −(v_free_S + W_SF·λ_F), by Gaussian elimination (W_SS is positive definite).
    let mut a = [[0.0; 6]; 6];
    let mut rhs = [0.0; 6];
    for (r, &i) in stuck[..n].iter().enumerate() {
        let mut b = -v_free[i];
        for j in 0..6 {
            if !stuck[..n].contains(&j) {
                b -= w[i][j] * guess[j];
            }
        }
        rhs[r] = b;
        for (c, &j) in stuck[..n].iter().enumerate() {
            a[r][c] = w[i][j];
        }
    }
    for col in 0..n {
        let pivot = a[col][col];
        if pivot.is_nan() || pivot <= 0.0 {
            return None;
        }
        for row in (col + 1)..n {
            let f = a[row][col] / pivot;
            for k in col..n {
                a[row][k] -= f * a[col][k];
            }
            rhs[row] -= f * rhs[col];
        }
    }
    for row in (0..n).rev() {
        let mut s = rhs[row];
        for k in (row + 1)..n {
            s -= a[row][k] * rhs[k];
        }
        rhs[row] = s / a[row][row];
    }
    for (r, &i) in stuck[..n].iter().enumerate() {
        if rhs[r].is_nan() || rhs[r].abs() > bound[i] {
            return None;
        }
        lambda[i] = rhs[r];
    }
    for i in 0..6 {
        if bound[i] > 0.0 && !stuck[..n].contains(&i) {
            let v = v_free[i] + row_dot(&w[i], &lambda);
            if v * lambda[i].signum() > STICK_VELOCITY_TOLERANCE_M_S {
                return None;
            }
        }
    }
    Some((lambda, n == 6))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The level without the early exit past the cutoff speed: `F_c` once `(v/v_s)² > 40`.
    fn level_by_the_exponent(f: &ScrewFriction, leg: usize, v: f64) -> f64 {
        let (c, s) = (f.coulomb_n[leg], f.static_n[leg]);
        let x = v / f.stribeck_velocity_m_s[leg];
        if s == c || x * x > STRIBECK_EXPONENT_CUTOFF {
            return c;
        }
        c + (s - c) * (-x * x).exp()
    }

    #[test]
    fn the_cutoff_speed_gives_the_levels_of_the_exponent_cutoff() {
        // Beyond the cutoff the exponential term is left out for any levels, even F_c = 0.
        let f = ScrewFriction {
            coulomb_n: [0.0, 15.0, 1e-3, 0.0, 2.0, 0.5],
            static_n: [25.0, 25.0, 1e3, 1e-9, 2.0, 0.7],
            stribeck_velocity_m_s: [5e-4, 1e-3, 3e-7, 1.0, 0.0, 0.1],
        };
        for leg in 0..6 {
            let threshold = CUTOFF_SPEED_PER_STRIBECK_VELOCITY * f.stribeck_velocity_m_s[leg];
            let cutoff = STRIBECK_EXPONENT_CUTOFF.sqrt() * f.stribeck_velocity_m_s[leg];
            let mut rates = vec![0.0, threshold, cutoff, 2.0 * threshold, 1e3];
            for k in 0..=2000 {
                rates.push(cutoff * (0.999 + 1e-6 * f64::from(k)));
            }
            for ulps in -64i64..=64 {
                for edge in [threshold, cutoff] {
                    rates.push(f64::from_bits((edge.to_bits() as i64 + ulps) as u64));
                }
            }
            for v in rates.into_iter().flat_map(|v| [v, -v]) {
                assert_eq!(
                    f.level_n(leg, v).to_bits(),
                    level_by_the_exponent(&f, leg, v).to_bits(),
                    "leg {leg}, v = {v:e}"
                );
            }
        }
    }

    /// A symmetric positive-definite W with off-diagonal coupling, from a seed.
    fn compliance(seed: u64) -> Mat6 {
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut b = [[0.0; 6]; 6];
        for row in b.iter_mut() {
            for v in row.iter_mut() {
                *v = next();
            }
        }
        let mut w = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                w[i][j] =
                    (0..6).map(|k| b[i][k] * b[j][k]).sum::<f64>() + if i == j { 0.3 } else { 0.0 };
            }
        }
        w
    }

    /// The complementarity conditions hold on random problems (stick, slip and mixed), and the
    /// result minimises `½λᵀWλ + λᵀv` (no box point nearby is lower).
    #[test]
    fn solution_meets_the_complementarity_conditions() {
        let mut mixed = 0;
        for seed in 0..400u64 {
            let w = compliance(seed);
            let v: [f64; 6] =
                std::array::from_fn(|i| ((seed * 7 + i as u64 * 13) % 11) as f64 - 5.0);
            let bound: [f64; 6] = std::array::from_fn(|i| {
                if i == (seed % 6) as usize {
                    0.0
                } else {
                    1.0 + (i as f64)
                }
            });
            let (lambda, _) = solve_friction(&w, &v, &bound, &[0.0; 6]);
            let objective = |l: &[f64; 6]| {
                0.5 * (0..6).map(|i| l[i] * row_dot(&w[i], l)).sum::<f64>() + row_dot(&v, l)
            };
            let mut stuck = 0;
            for i in 0..6 {
                let v_plus = v[i] + row_dot(&w[i], &lambda);
                assert!(lambda[i].abs() <= bound[i]);
                if bound[i] == 0.0 {
                    assert_eq!(lambda[i], 0.0);
                } else if lambda[i].abs() < bound[i] {
                    assert!(
                        v_plus.abs() < 1e-9,
                        "seed {seed} leg {i}: stuck at {v_plus}"
                    );
                    stuck += 1;
                } else {
                    assert!(v_plus * lambda[i] <= 1e-12, "seed {seed} leg {i}");
                }
                for delta in [-1e-6, 1e-6] {
                    let mut other = lambda;
                    other[i] = (other[i] + delta).clamp(-bound[i], bound[i]);
                    assert!(objective(&other) >= objective(&lambda) - 1e-12);
                }
            }
            if stuck > 0 && stuck < 5 {
                mixed += 1;
            }
        }
        assert!(mixed > 50, "only {mixed} problems mixed stick and slip");
    }

    #[test]
    fn validation_names_the_leg_and_field() {
        let mut f = ScrewFriction::default();
        assert!(f.validate().is_ok() && !f.is_on());
        f.coulomb_n[2] = 5.0;
        f.static_n[2] = 4.0;
        let e = f.validate().unwrap_err();
        assert_eq!((e.leg, e.field), (2, "static_n"));
        assert!(e.to_string().contains("leg 3"));
        f.static_n[2] = 6.0;
        assert_eq!(f.validate().unwrap_err().field, "stribeck_velocity_m_s");
        f.stribeck_velocity_m_s[2] = 1e-3;
        assert!(f.validate().is_ok() && f.is_on());
        assert_eq!(f.level_n(2, 0.0), 6.0);
        assert!((f.level_n(2, 1e-3) - (5.0 + (-1.0f64).exp())).abs() < 1e-15);
    }
}
