//! Helpers shared by the host tests: a small deterministic random source and reachable poses.
// Not every test file uses every helper; index loops follow the formulas.
#![allow(dead_code, clippy::needless_range_loop)]

/// xorshift64*: deterministic, good enough to spread test poses.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// Uniform in [−1, 1).
    pub fn signed_unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        bits as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// A pose within the default platform's workspace: ±30 mm in x, y, 0.22–0.30 m in z, ±0.15 rad.
pub fn random_pose(rng: &mut Rng) -> [f64; 6] {
    [
        0.03 * rng.signed_unit(),
        0.03 * rng.signed_unit(),
        0.26 + 0.04 * rng.signed_unit(),
        0.15 * rng.signed_unit(),
        0.15 * rng.signed_unit(),
        0.15 * rng.signed_unit(),
    ]
}

use stewart_control::{AnyController, ControlInput, Controller, ControllerConfig};
use stewart_model::{inverse_kinematics, Geometry, Integrator, Params, Plant};

/// What a closed-loop run measured (leg errors are reference − true leg length).
#[derive(Debug, Clone, Copy)]
pub struct RunStats {
    pub rms_leg_error_m: f64,
    pub max_leg_error_m: f64,
    pub rms_pose_error: [f64; 6],
    pub peak_current_a: f64,
    pub electrical_in_j: f64,
}

/// Runs `config` against the default plant (exponential integrator, 4 plant steps per period)
/// in lockstep, with the wire's quantisation (leg lengths to 1 µm, voltages to 1 mV), from the
/// home pose, and measures tracking from `from_s` on.
pub fn run_closed_loop(
    config: &ControllerConfig,
    reference: impl Fn(f64) -> [f64; 6],
    period_s: f64,
    duration_s: f64,
    from_s: f64,
    pose_stream: bool,
) -> RunStats {
    let params = Params::default();
    let geometry = Geometry::from_params(&params);
    let home = params.home.as_pose();
    let mut plant = Plant::new(
        &params,
        Integrator::Exponential,
        period_s / 4.0,
        home,
        [0.0; 6],
    )
    .expect("plant");
    let mut controller = AnyController::new(config).expect("valid configuration");
    let quantise_m = |m: f64| ((m * 1e6).round() / 1e6) as f32;
    let (mut sum_leg, mut max_leg, mut count) = (0.0, 0.0f64, 0usize);
    let mut sum_pose = [0.0; 6];
    let mut peak_current_a = 0.0f64;
    let periods = (duration_s / period_s).round() as usize;
    for k in 0..=periods {
        let t_s = k as f64 * period_s;
        let outputs = plant.outputs();
        let reference_pose = reference(t_s);
        let reference_leg = inverse_kinematics(&geometry, &reference_pose).length_m;
        if t_s >= from_s {
            for leg in 0..6 {
                let error = reference_leg[leg] - outputs.leg_length_m[leg];
                sum_leg += error * error;
                max_leg = max_leg.max(error.abs());
            }
            for axis in 0..6 {
                let error = reference_pose[axis] - outputs.pose[axis];
                sum_pose[axis] += error * error;
            }
            count += 1;
        }
        for current in outputs.current_a {
            peak_current_a = peak_current_a.max(current.abs());
        }
        if k == periods {
            break;
        }
        let input = ControlInput {
            t_s: t_s as f32,
            measured_leg_m: outputs.measured_leg_length_m.map(quantise_m),
            reference_leg_m: reference_leg.map(quantise_m),
            measured_pose: pose_stream
                .then(|| outputs.pose.map(|v| ((v * 1e6).round() / 1e6) as f32)),
        };
        let voltages = controller
            .update(&input)
            .map(|v| (f64::from(v) * 1e3).round() / 1e3);
        plant.step(&voltages, period_s).expect("plant step");
    }
    let n = count as f64;
    RunStats {
        rms_leg_error_m: (sum_leg / (6.0 * n)).sqrt(),
        max_leg_error_m: max_leg,
        rms_pose_error: sum_pose.map(|s| (s / n).sqrt()),
        peak_current_a,
        electrical_in_j: plant.energy().electrical_in_j,
    }
}
