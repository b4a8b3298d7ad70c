//! Cost of one `update` of every closed-loop law on the host, on a moving reference (the
//! pose-space laws take their usual one or two warm-started Newton steps per sample).
//! `cargo bench -p stewart-control --bench laws`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stewart_control::kinematics::{legs_and_jacobian, Geometry};
use stewart_control::{AnyController, ControlInput, Controller};

/// 2000 samples of a 1 kHz loop: a 1 Hz heave-and-roll sine with the measurement 50 µm behind.
fn inputs() -> Vec<ControlInput> {
    let geometry = Geometry::default();
    (0..2000)
        .map(|k| {
            let t_s = k as f32 * 0.001;
            let phase = 2.0 * std::f32::consts::PI * t_s;
            let reference = [
                0.0,
                0.0,
                0.25 + 0.005 * phase.sin(),
                0.02 * phase.sin(),
                0.0,
                0.0,
            ];
            let mut measured = reference;
            measured[2] -= 5e-5;
            ControlInput {
                t_s,
                measured_leg_m: legs_and_jacobian(&geometry, &measured).0.length_m,
                reference_leg_m: legs_and_jacobian(&geometry, &reference).0.length_m,
                measured_pose: None,
            }
        })
        .collect()
}

fn bench_laws(c: &mut Criterion) {
    let laws = stewart_control::benchmark_laws::benchmark_laws();
    let inputs = inputs();
    let mut group = c.benchmark_group("update");
    for (name, config) in laws {
        let mut controller = AnyController::new(&config).expect("valid configuration");
        let mut k = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % inputs.len();
                if k == 0 {
                    controller.reset();
                }
                black_box(controller.update(black_box(&inputs[k])))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_laws);
criterion_main!(benches);
