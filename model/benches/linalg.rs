//! The hand-written linear-algebra kernels of the plant against nalgebra's static types
//! (`SMatrix`, `SVector`, `Rotation3`, `UnitQuaternion`; nothing on the heap), on the data the
//! plant solves and multiplies: `M + (M_a/K_a)·JᵀJ` (the SPD matrix of eq. 19 and of the
//! exponential integrator), `J` (eq. 5; its transpose for the statics `J⁻ᵀG`), `M·Ẋ`, `Jᵀ·Φ`,
//! `J·Ẍ`, `R` from the pose's Euler angles, `R·p_i` for the six platform joints and the six
//! moment arms `r_i × n_i`, at an off-home state, and the Jacobian (eq. 5, with eq. 7) on arrays
//! against `kinematics.rs`, which uses nalgebra. Each benchmark is a pair `<kernel>/hand` and
//! `<kernel>/nalgebra` with the same inputs, each side in its own layout (row-major arrays,
//! column-major `SMatrix`) converted before timing. `tests/nalgebra_kernels.rs` checks that the
//! pairs give the same numbers.
//!
//! `cargo bench -p stewart-model --bench linalg`; the clock is the thread's CPU time (see
//! `common/mod.rs`).

mod common;

use std::hint::black_box;
use std::time::Duration;

use common::BenchTime;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use stewart_model::linalg::{
    cholesky_solve6, cross3, dot6, lu_singular6, lu_solve6, lu_solve6_transposed, mat3_vec,
    mat6_t_vec, mat6_vec, Ldlt6, Mat6,
};
use stewart_model::{
    euler_rate_matrix, inverse_kinematics, jacobian, orientation_quaternion, rotation_matrix,
    Geometry, Model, Params,
};

/// The plant's data at one off-home state.
struct Data {
    pose: [f64; 6],
    rate: [f64; 6],
    /// `M + (M_a/K_a)·JᵀJ`.
    loaded_mass: Mat6,
    mass: Mat6,
    jacobian: Mat6,
    gravity: [f64; 6],
    /// A right-hand side of eq. (19) / a leg-force vector / a pose acceleration.
    rhs: [f64; 6],
    arms: [[f64; 3]; 6],
    units: [[f64; 3]; 6],
    platform_joints: [[f64; 3]; 6],
}

fn data() -> Data {
    let params = Params::default();
    let model = Model::new(&params).unwrap();
    let pose = [0.01, -0.02, 0.26, 0.05, -0.04, 0.1];
    let rate = [0.1, 0.05, -0.02, 0.3, -0.2, 0.1];
    let terms = model.terms(&pose, &rate);
    let reflected = model.actuator().reflected_mass_kg;
    let loaded_mass = std::array::from_fn(|i| {
        std::array::from_fn(|j| terms.mass[i][j] + reflected * terms.jacobian_gram[i][j])
    });
    let legs = inverse_kinematics(model.geometry(), &pose);
    Data {
        pose,
        rate,
        loaded_mass,
        mass: terms.mass,
        jacobian: terms.jacobian,
        gravity: terms.gravity,
        rhs: [12.0, -3.5, 40.1, 0.7, -1.2, 0.3],
        arms: legs.arm_m,
        units: legs.unit,
        platform_joints: model.geometry().platform_joints_m,
    }
}

/// A row-major array as an `SMatrix`.
fn matrix6(m: &Mat6) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| m[i][j])
}

fn solves(c: &mut Criterion<BenchTime>) {
    let d = data();
    let (a, j, b) = (
        matrix6(&d.loaded_mass),
        matrix6(&d.jacobian),
        Vector6::from(d.rhs),
    );
    let gravity = Vector6::from(d.gravity);
    let mut group = c.benchmark_group("cholesky6");
    // What `Model::solve_acceleration` does: factorise and solve once.
    group.bench_function("factor_solve/hand", |bench| {
        bench.iter(|| cholesky_solve6(black_box(&d.loaded_mass), black_box(&d.rhs)).unwrap())
    });
    group.bench_function("factor_solve/nalgebra", |bench| {
        bench.iter(|| black_box(a).cholesky().unwrap().solve(black_box(&b)))
    });
    // What the exponential step with screw friction does: one factor, seven solves with it.
    let mut factor = Ldlt6::ZERO;
    assert_eq!(
        Ldlt6::factor_n(|_, i, k| d.loaded_mass[i][k], [&mut factor]),
        [true]
    );
    let cholesky = a.cholesky().unwrap();
    group.bench_function("solve_factored/hand", |bench| {
        bench.iter(|| black_box(&factor).solve(black_box(&d.rhs)))
    });
    group.bench_function("solve_factored/nalgebra", |bench| {
        bench.iter(|| black_box(&cholesky).solve(black_box(&b)))
    });
    group.finish();

    let mut group = c.benchmark_group("lu6");
    // Newton–Raphson forward kinematics: `J·ΔX = −residual`.
    group.bench_function("solve/hand", |bench| {
        bench.iter(|| lu_solve6(black_box(&d.jacobian), black_box(&d.rhs)).unwrap())
    });
    group.bench_function("solve/nalgebra", |bench| {
        bench.iter(|| black_box(j).lu().solve(black_box(&b)).unwrap())
    });
    // The statics and the reference check: `Jᵀ·F = G`.
    group.bench_function("solve_transposed/hand", |bench| {
        bench.iter(|| lu_solve6_transposed(black_box(&d.jacobian), black_box(&d.gravity)).unwrap())
    });
    group.bench_function("solve_transposed/nalgebra", |bench| {
        bench.iter(|| {
            black_box(j)
                .transpose()
                .lu()
                .solve(black_box(&gravity))
                .unwrap()
        })
    });
    // The plant's per-step singularity test of J: a pivot below 1e-12 of the largest entry.
    group.bench_function("singular_test/hand", |bench| {
        bench.iter(|| lu_singular6(black_box(&d.jacobian)))
    });
    group.bench_function("singular_test/nalgebra", |bench| {
        bench.iter(|| nalgebra_singular(black_box(&j)))
    });
    group.finish();
}

/// [`lu_singular6`]'s test with nalgebra's LU: a pivot below `1e-12` times the largest |entry|.
fn nalgebra_singular(m: &Matrix6<f64>) -> bool {
    let scale = m.amax();
    if !(scale.is_finite() && scale > 0.0) {
        return true;
    }
    let threshold = 1e-12 * scale;
    let lu = m.lu();
    lu.u()
        .diagonal()
        .iter()
        .any(|p| p.is_nan() || p.abs() <= threshold)
}

fn products(c: &mut Criterion<BenchTime>) {
    let d = data();
    let (m, j, v) = (matrix6(&d.mass), matrix6(&d.jacobian), Vector6::from(d.rhs));
    let rate = Vector6::from(d.rate);
    let mut group = c.benchmark_group("product6");
    // Eq. (14): `J·Ẍ`; kinetic energy: `M·Ẋ`.
    group.bench_function("mat_vec/hand", |bench| {
        bench.iter(|| mat6_vec(black_box(&d.mass), black_box(&d.rhs)))
    });
    group.bench_function("mat_vec/nalgebra", |bench| {
        bench.iter(|| black_box(&m) * black_box(&v))
    });
    // Eq. (19)'s right-hand side: `Jᵀ·Φ`.
    group.bench_function("mat_t_vec/hand", |bench| {
        bench.iter(|| mat6_t_vec(black_box(&d.jacobian), black_box(&d.rhs)))
    });
    group.bench_function("mat_t_vec/nalgebra", |bench| {
        bench.iter(|| black_box(&j).tr_mul(black_box(&v)))
    });
    // The same two products on the plant's row-major arrays read as nalgebra matrices without
    // a copy (`Matrix6::from` takes the rows as columns, i.e. the transpose): what
    // `linalg::mat6_vec` and `mat6_t_vec` would be on nalgebra.
    group.bench_function("mat_vec_on_rows/nalgebra", |bench| {
        bench.iter(|| Matrix6::from(*black_box(&d.mass)).tr_mul(&Vector6::from(*black_box(&d.rhs))))
    });
    group.bench_function("mat_t_vec_on_rows/nalgebra", |bench| {
        bench.iter(|| Matrix6::from(*black_box(&d.jacobian)) * Vector6::from(*black_box(&d.rhs)))
    });
    // The rigid-body kinetic energy `½ẊᵀMẊ`.
    group.bench_function("quadratic_form/hand", |bench| {
        bench.iter(|| {
            let rate = black_box(&d.rate);
            0.5 * dot6(rate, &mat6_vec(black_box(&d.mass), rate))
        })
    });
    group.bench_function("quadratic_form/nalgebra", |bench| {
        bench.iter(|| {
            let rate = black_box(&rate);
            0.5 * rate.dot(&(black_box(&m) * rate))
        })
    });
    group.finish();
}

fn rotations(c: &mut Criterion<BenchTime>) {
    let d = data();
    let [roll, pitch, yaw] = [d.pose[3], d.pose[4], d.pose[5]];
    let mut group = c.benchmark_group("rotation");
    group.bench_function("matrix_from_euler/hand", |bench| {
        bench.iter(|| rotation_matrix(black_box(roll), black_box(pitch), black_box(yaw)))
    });
    group.bench_function("matrix_from_euler/nalgebra", |bench| {
        bench.iter(|| {
            Rotation3::from_euler_angles(black_box(roll), black_box(pitch), black_box(yaw))
        })
    });
    group.bench_function("quaternion_from_euler/hand", |bench| {
        bench.iter(|| orientation_quaternion(black_box(roll), black_box(pitch), black_box(yaw)))
    });
    group.bench_function("quaternion_from_euler/nalgebra", |bench| {
        bench.iter(|| {
            UnitQuaternion::from_euler_angles(black_box(roll), black_box(pitch), black_box(yaw))
        })
    });
    // Eq. (7)'s `R·p_i` for the six platform joints.
    let r = rotation_matrix(roll, pitch, yaw);
    let rotation = Rotation3::from_euler_angles(roll, pitch, yaw);
    let joints = d.platform_joints.map(Vector3::from);
    group.bench_function("six_joints/hand", |bench| {
        bench.iter(|| {
            let r = black_box(&r);
            black_box(&d.platform_joints).map(|p| mat3_vec(r, p))
        })
    });
    group.bench_function("six_joints/nalgebra", |bench| {
        bench.iter(|| {
            let rotation = black_box(&rotation);
            black_box(&joints).map(|p| rotation * p)
        })
    });
    group.finish();

    // The moment arms `u_i = r_i × n_i` of the six legs (eq. 5's Jacobian rows).
    let arms = d.arms.map(Vector3::from);
    let units = d.units.map(Vector3::from);
    let mut group = c.benchmark_group("cross");
    group.bench_function("six_moment_arms/hand", |bench| {
        bench.iter(|| {
            let (arms, units) = (black_box(&d.arms), black_box(&d.units));
            std::array::from_fn::<_, 6, _>(|i| cross3(arms[i], units[i]))
        })
    });
    group.bench_function("six_moment_arms/nalgebra", |bench| {
        bench.iter(|| {
            let (arms, units) = (black_box(&arms), black_box(&units));
            std::array::from_fn::<_, 6, _>(|i| arms[i].cross(&units[i]))
        })
    });
    group.finish();
}

/// Eq. (7) and the Jacobian of eq. (5) as `kinematics.rs` wrote them on arrays before it used
/// nalgebra (the same operations in the same order; `kinematics_on_arrays` checks the bits).
fn jacobian_on_arrays(geometry: &Geometry, pose: &[f64; 6]) -> ([f64; 6], Mat6) {
    let add = |a: [f64; 3], b: [f64; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let r = rotation_matrix(pose[3], pose[4], pose[5]);
    let e = euler_rate_matrix(pose[4], pose[5]);
    let p = [pose[0], pose[1], pose[2]];
    // The inverse kinematics first (`kinematics::inverse_kinematics` also returns `L_i`, which `jacobian` drops)...
    let (mut arms, mut lengths, mut units) = ([[0.0; 3]; 6], [0.0; 6], [[0.0; 3]; 6]);
    for leg in 0..6 {
        let arm = mat3_vec(&r, geometry.platform_joints_m[leg]);
        let v = sub(add(arm, p), geometry.base_joints_m[leg]);
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let inverse = 1.0 / l;
        arms[leg] = arm;
        lengths[leg] = l;
        units[leg] = [inverse * v[0], inverse * v[1], inverse * v[2]];
    }
    // ...then the rows `[n_iᵀ, (r_i × n_i)ᵀ·E]`.
    let mut j = [[0.0; 6]; 6];
    for leg in 0..6 {
        let (n, w) = (units[leg], cross3(arms[leg], units[leg]));
        let u: [f64; 3] = std::array::from_fn(|k| e[0][k] * w[0] + e[1][k] * w[1] + e[2][k] * w[2]);
        j[leg] = [n[0], n[1], n[2], u[0], u[1], u[2]];
    }
    (lengths, j)
}

/// Inverse kinematics and the Jacobian (`jacobian` runs the inverse kinematics too): the
/// arrays of `jacobian_on_arrays` against `kinematics.rs` on nalgebra's `Rotation3`/`Vector3`.
fn kinematics_on_arrays(c: &mut Criterion<BenchTime>) {
    let d = data();
    let params = Params::default();
    let geometry = Geometry::from_params(&params);
    let (lengths, j) = jacobian_on_arrays(&geometry, &d.pose);
    let bits = |m: &Mat6| m.map(|row| row.map(f64::to_bits));
    assert_eq!(bits(&j), bits(&jacobian(&geometry, &d.pose)));
    assert_eq!(
        lengths.map(f64::to_bits),
        inverse_kinematics(&geometry, &d.pose)
            .length_m
            .map(f64::to_bits)
    );
    let mut group = c.benchmark_group("kinematics");
    group.bench_function("jacobian/hand", |bench| {
        bench.iter(|| jacobian_on_arrays(black_box(&geometry), black_box(&d.pose)))
    });
    group.bench_function("jacobian/nalgebra", |bench| {
        bench.iter(|| jacobian(black_box(&geometry), black_box(&d.pose)))
    });
    group.finish();
}

fn config() -> Criterion<BenchTime> {
    common::criterion(Duration::from_secs(4), 60)
}

criterion_group! {
    name = benches;
    config = config();
    targets = solves, products, rotations, kinematics_on_arrays
}
criterion_main!(benches);
