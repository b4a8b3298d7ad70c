//! The runner's default plant step for a 1 kHz controller is one exponential step per period
//! (h = 1 ms). Its closed-loop error against the continuous-time reference (rk4 at h = 10 µs)
//! is bounded here, on a heave step and on a six-axis move under the suite's per-leg PID; and
//! the exponential scheme's order of convergence is measured (first order, as designed).

use stewart_model::{inverse_kinematics, Geometry, Integrator, Params, Plant};

const PERIOD_S: f64 = 1e-3;
/// The suite's per-leg PID (scenarios/pid_step_heave.yaml), V/m, V/(m·s), V·s/m.
const KP: f64 = 20_000.0;
const KI: f64 = 200_000.0;
const KD: f64 = 40.0;

/// A reference pose that steps at t = 0 from home.
#[derive(Clone, Copy)]
enum Move {
    /// +10 mm in z.
    Heave,
    /// 5 mm x, −4 mm y, +6 mm z, 0.02 rad roll, −0.015 rad pitch, 0.03 rad yaw.
    SixAxis,
}

impl Move {
    fn target(self, home: [f64; 6]) -> [f64; 6] {
        let offset = match self {
            Move::Heave => [0.0, 0.0, 0.01, 0.0, 0.0, 0.0],
            Move::SixAxis => [0.005, -0.004, 0.006, 0.02, -0.015, 0.03],
        };
        std::array::from_fn(|i| home[i] + offset[i])
    }
}

/// One closed-loop run: the pose at every controller sample and the electrical energy in.
struct Run {
    poses: Vec<[f64; 6]>,
    energy_in_j: f64,
}

/// Discrete PID on every leg length (eq. 21: the integral includes e_k) at 1 kHz, voltages held
/// over each period, for `duration_s`.
fn closed_loop(integrator: Integrator, h: f64, motion: Move, duration_s: f64) -> Run {
    let params = Params::default();
    let home = params.home.as_pose();
    let geometry = Geometry::from_params(&params);
    let reference_m = inverse_kinematics(&geometry, &motion.target(home)).length_m;
    let mut plant = Plant::new(&params, integrator, h, home, [0.0; 6]).unwrap();
    let mut integral = [0.0; 6];
    let mut previous_error = [0.0; 6];
    let periods = (duration_s / PERIOD_S).round() as usize;
    let mut poses = Vec::with_capacity(periods + 1);
    for k in 0..=periods {
        let outputs = plant.outputs();
        poses.push(outputs.pose);
        if k == periods {
            break;
        }
        let mut volts = [0.0; 6];
        for i in 0..6 {
            let error = reference_m[i] - outputs.leg_length_m[i];
            integral[i] += error * PERIOD_S;
            let derivative = if k == 0 {
                0.0
            } else {
                (error - previous_error[i]) / PERIOD_S
            };
            previous_error[i] = error;
            volts[i] = KP * error + KI * integral[i] + KD * derivative;
        }
        plant.step(&volts, PERIOD_S).unwrap();
    }
    Run {
        poses,
        energy_in_j: plant.energy().electrical_in_j,
    }
}

/// Largest |difference| over the run per pose coordinate.
fn max_deviation(a: &Run, b: &Run) -> [f64; 6] {
    let mut worst = [0.0_f64; 6];
    for (pa, pb) in a.poses.iter().zip(&b.poses) {
        for i in 0..6 {
            worst[i] = worst[i].max((pa[i] - pb[i]).abs());
        }
    }
    worst
}

#[test]
fn default_step_stays_within_bounds_of_the_rk4_reference() {
    for motion in [Move::Heave, Move::SixAxis] {
        let reference = closed_loop(Integrator::Rk4, 1e-5, motion, 0.3);
        let default = closed_loop(Integrator::Exponential, PERIOD_S, motion, 0.3);
        let home = Params::default().home.as_pose();
        let target = motion.target(home);
        let deviation = max_deviation(&default, &reference);
        for i in 0..6 {
            let amplitude = (target[i] - home[i]).abs();
            // A coordinate the move does not ask for must stay as still as in the reference.
            let bound = if amplitude > 0.0 {
                0.005 * amplitude
            } else {
                1e-6
            };
            assert!(
                deviation[i] <= bound,
                "coordinate {i}: deviation {:.3e} from rk4 exceeds {bound:.3e} ({:?})",
                deviation[i],
                deviation
            );
        }
        let energy_error = (default.energy_in_j / reference.energy_in_j - 1.0).abs();
        assert!(
            energy_error < 0.03,
            "electrical energy in differs by {:.2} % (default {}, rk4 {})",
            energy_error * 100.0,
            default.energy_in_j,
            reference.energy_in_j
        );
        // The loop really moved the platform most of the way (the comparison is not of two
        // platforms at rest).
        let end = default.poses.last().unwrap();
        assert!(
            (end[2] - home[2]).abs() > 0.5 * (target[2] - home[2]).abs(),
            "final z {}",
            end[2]
        );
        eprintln!(
            "deviation from rk4 {deviation:?}, energy in {:.3} %",
            energy_error * 100.0
        );
    }
}

#[test]
fn exponential_converges_to_rk4_at_first_order() {
    let reference = closed_loop(Integrator::Rk4, 1e-5, Move::SixAxis, 0.1);
    let errors: Vec<f64> = [1e-3, 0.5e-3, 0.25e-3]
        .iter()
        .map(|&h| {
            let run = closed_loop(Integrator::Exponential, h, Move::SixAxis, 0.1);
            max_deviation(&run, &reference)[2]
        })
        .collect();
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            (order - 1.0).abs() < 0.25,
            "measured order {order} (errors in z {errors:?})"
        );
    }
}
