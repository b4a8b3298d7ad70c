//! Time per plant step for each integrator, per evaluation of M/V/G/J, and per reference-check
//! sample (`check_pose`, `motor_force_needed_n`).
//! `cargo bench -p stewart-model`. Each `plant_step` iteration runs 100 plant steps (one
//! `Plant::step` over a period of 100·h), so the time per plant step is the median / 100.
//!
//! The machine is shared with other builds, so the measurement is the benchmark thread's own CPU
//! time (`CLOCK_THREAD_CPUTIME_ID`): time while the thread is preempted is not counted. Set
//! `STEWART_BENCH_WALL_CLOCK=1` to measure wall-clock time instead.

mod common;
mod effects;

use std::hint::black_box;
use std::time::Duration;

use common::BenchTime;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use stewart_model::{
    check_pose, hold_voltages, jacobian, motor_force_needed_n, pose_clearances, Integrator,
    MechanismLimits, Model, Params, Plant,
};

const SUBSTEPS: u64 = 100;

fn plant_step(c: &mut Criterion<BenchTime>) {
    let params = Params::default();
    let home = params.home.as_pose();
    let volts = hold_voltages(&params, &home).unwrap();
    let mut group = c.benchmark_group("plant_step_x100");
    group.throughput(Throughput::Elements(SUBSTEPS));
    for (integrator, h) in [
        (Integrator::Euler, 1e-4),
        (Integrator::Rk4, 1e-4),
        (Integrator::Exponential, 1e-3),
    ] {
        // Constant voltages hold the platform only neutrally (no position feedback), so each
        // iteration starts from a fresh copy of the plant at home.
        let fresh = Plant::new(&params, integrator, h, home, [0.0; 6]).unwrap();
        let period = SUBSTEPS as f64 * h;
        group.bench_function(integrator.name(), |b| {
            b.iter_batched_ref(
                || fresh.clone(),
                |plant| plant.step(black_box(&volts), black_box(period)).unwrap(),
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
    // What the runner pays per 1 kHz controller period with the default plant step: one
    // exponential plant step (h = period = 1 ms) plus the outputs and energies at its end.
    let mut period_group = c.benchmark_group("controller_period");
    let fresh = Plant::new(&params, Integrator::Exponential, 1e-3, home, [0.0; 6]).unwrap();
    period_group.bench_function("exponential_1ms", |b| {
        b.iter_batched_ref(
            || fresh.clone(),
            |plant| plant.step(black_box(&volts), black_box(1e-3)).unwrap(),
            BatchSize::SmallInput,
        )
    });
    // The same period as the runner's loop sees it: one plant that keeps running (its state
    // and terms stay in cache), a proportional leg-length controller holding it at home, and
    // the outputs read every period.
    let mut plant = Plant::new(&params, Integrator::Exponential, 1e-3, home, [0.0; 6]).unwrap();
    let home_legs = plant.outputs().leg_length_m;
    let gain_v_per_m = 200.0;
    period_group.bench_function("exponential_1ms_closed_loop", |b| {
        b.iter(|| {
            let legs = plant.outputs().measured_leg_length_m;
            let command: [f64; 6] =
                std::array::from_fn(|i| volts[i] + gain_v_per_m * (home_legs[i] - legs[i]));
            plant.step(black_box(&command), black_box(1e-3)).unwrap();
        })
    });
    period_group.finish();
}

/// The cost of the plant effects per 1 ms exponential plant step, each case of
/// `effects::cases` against `off`: held at home by the hold voltages for 100 plant steps (with
/// screw friction every leg is stuck), and `effects::SineLoop`'s closed loop, one iteration per
/// cycle of the sine, i.e. 500 periods, so the time per period is the median / 500 (the legs
/// slip, stop and reverse). Every iteration starts from the same state, the plant after a first
/// cycle. `effects_ratio.rs` measures the same cycles' ratios against `off` pair by pair.
fn plant_effects(c: &mut Criterion<BenchTime>) {
    let params = Params::default();
    let home = params.home.as_pose();
    let volts = hold_voltages(&params, &home).unwrap();
    let mut group = c.benchmark_group("plant_effects");
    for (name, options) in effects::cases() {
        let fresh = effects::plant_at_home(&params, options);
        let period = SUBSTEPS as f64 * 1e-3;
        group.bench_function(format!("held_x100/{name}"), |b| {
            b.iter_batched_ref(
                || fresh.clone(),
                |plant| plant.step(black_box(&volts), black_box(period)).unwrap(),
                BatchSize::SmallInput,
            )
        });
        let (sine, warm) = effects::SineLoop::warmed(&params, options);
        group.bench_function(format!("sine_closed_loop/{name}"), |b| {
            b.iter_batched_ref(
                || warm.clone(),
                |plant| sine.cycle(plant),
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

fn evaluation(c: &mut Criterion<BenchTime>) {
    let params = Params::default();
    let model = Model::new(&params).unwrap();
    let pose = [0.01, -0.02, 0.26, 0.05, -0.04, 0.1];
    let rate = [0.1, 0.05, -0.02, 0.3, -0.2, 0.1];
    let current = [0.1, 0.2, 0.05, -0.1, 0.0, 0.3];
    let mut group = c.benchmark_group("evaluation");
    group.bench_function("terms_m_v_g_j", |b| {
        b.iter(|| model.terms(black_box(&pose), black_box(&rate)))
    });
    group.bench_function("terms_and_eq19_acceleration", |b| {
        b.iter(|| {
            let terms = model.terms(black_box(&pose), black_box(&rate));
            model
                .pose_acceleration(&terms, black_box(&current))
                .unwrap()
        })
    });
    group.bench_function("jacobian", |b| {
        b.iter(|| jacobian(model.geometry(), black_box(&pose)))
    });
    group.finish();
}

/// What the runner's reference check pays per controller sample: `check_pose` and
/// `motor_force_needed_n` at a pose off home that passes every limit.
fn reference_check(c: &mut Criterion<BenchTime>) {
    let params = Params::default();
    let model = Model::new(&params).unwrap();
    let limits = MechanismLimits::default();
    let pose = [0.01, -0.02, 0.26, 0.05, -0.04, 0.1];
    let rate = [0.1, 0.05, -0.02, 0.3, -0.2, 0.1];
    let acceleration = [0.5, -0.3, 1.0, 2.0, -1.0, 0.5];
    assert!(check_pose(&params, model.geometry(), &limits, &pose).is_ok());
    let mut group = c.benchmark_group("reference_check");
    group.bench_function("check_pose", |b| {
        b.iter(|| check_pose(&params, model.geometry(), &limits, black_box(&pose)))
    });
    group.bench_function("pose_clearances", |b| {
        b.iter(|| pose_clearances(model.geometry(), black_box(&pose)))
    });
    group.bench_function("motor_force_needed_n", |b| {
        b.iter(|| {
            motor_force_needed_n(
                &model,
                black_box(&pose),
                black_box(&rate),
                black_box(&acceleration),
            )
        })
    });
    group.finish();
}

fn short() -> Criterion<BenchTime> {
    common::criterion(Duration::from_secs(3), 30)
}

criterion_group! {
    name = benches;
    config = short();
    targets = plant_step, plant_effects, evaluation, reference_check
}
criterion_main!(benches);
