//! Time per plant step for each integrator, and per evaluation of M/V/G/J.
//! `cargo bench -p stewart-model`. Each `plant_step` iteration runs 100 plant steps (one
//! `Plant::step` over a period of 100·h), so the time per plant step is the median / 100.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use stewart_model::{hold_voltages, jacobian, Integrator, Model, Params, Plant};

const SUBSTEPS: u64 = 100;

fn plant_step(c: &mut Criterion) {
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
}

fn evaluation(c: &mut Criterion) {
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

fn short() -> Criterion {
    Criterion::default()
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(30)
}

criterion_group! {
    name = benches;
    config = short();
    targets = plant_step, evaluation
}
criterion_main!(benches);
