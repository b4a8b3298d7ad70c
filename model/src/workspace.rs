//! The reachable region of a parameter set: for a pose with every coordinate fixed but the
//! heave z, the interval of z that [`check_pose`] accepts (stroke, joint angles, leg clearance).
//! Pure functions; `stewart-run inspect --workspace` tabulates and plots them on a grid.

use crate::kinematics::Geometry;
use crate::limits::{check_pose, MechanismLimits};
use crate::params::Params;

/// A closed interval of reachable heave, m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HeaveInterval {
    pub min_m: f64,
    pub max_m: f64,
}

impl HeaveInterval {
    /// `max − min`, m.
    pub fn span_m(&self) -> f64 {
        self.max_m - self.min_m
    }

    /// Whether `z_m` lies in the interval.
    pub fn contains(&self, z_m: f64) -> bool {
        z_m >= self.min_m && z_m <= self.max_m
    }
}

/// How finely z is searched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeaveSearch {
    /// Scan step, m: feasible runs shorter than this can be missed.
    pub scan_step_m: f64,
    /// Edge accuracy after bisection, m.
    pub tolerance_m: f64,
}

impl Default for HeaveSearch {
    fn default() -> Self {
        HeaveSearch {
            scan_step_m: 1e-3,
            tolerance_m: 1e-6,
        }
    }
}

/// The widest interval of z for which the pose `[x, y, z, roll, pitch, yaw]` (with `z`
/// replaced) passes [`check_pose`], or `None` if no z does. z is scanned from 0 to
/// `stroke_max_m` (no leg reaches higher) at `search.scan_step_m`, and both edges of the widest
/// feasible run are refined by bisection to `search.tolerance_m`.
pub fn heave_interval(
    params: &Params,
    geometry: &Geometry,
    limits: &MechanismLimits,
    pose: &[f64; 6],
    search: &HeaveSearch,
) -> Option<HeaveInterval> {
    let feasible = |z_m: f64| {
        let mut p = *pose;
        p[2] = z_m;
        check_pose(params, geometry, limits, &p).is_ok()
    };
    let z_top = params.leg.stroke_max_m;
    let steps = (z_top / search.scan_step_m).ceil() as usize;
    let z_at = |k: usize| (k as f64 * search.scan_step_m).min(z_top);
    // Widest run of feasible scan points, as index ranges [first, last].
    let mut best: Option<(usize, usize)> = None;
    let mut run_start: Option<usize> = None;
    for k in 1..=steps + 1 {
        let ok = k <= steps && feasible(z_at(k));
        match (ok, run_start) {
            (true, None) => run_start = Some(k),
            (false, Some(start)) => {
                let last = k - 1;
                if best.is_none_or(|(a, b)| last - start > b - a) {
                    best = Some((start, last));
                }
                run_start = None;
            }
            _ => {}
        }
    }
    let (first, last) = best?;
    let refine = |mut inside: f64, mut outside: f64| {
        while (inside - outside).abs() > search.tolerance_m {
            let mid = 0.5 * (inside + outside);
            if feasible(mid) {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        inside
    };
    let min_m = refine(z_at(first), z_at(first - 1));
    let max_m = if last == steps {
        z_at(last)
    } else {
        refine(z_at(last), z_at(last + 1))
    };
    Some(HeaveInterval { min_m, max_m })
}
