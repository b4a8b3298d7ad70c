//! Runs `COUNT` updates of one law on the bench's moving reference, for instruction counting:
//!
//! ```sh
//! cargo build --release -p stewart-control --example update_instructions
//! for n in 0 10000; do valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!   target/release/examples/update_instructions computed_torque $n 2>&1 | grep refs; done
//! ```
//! (instructions per update = difference of the two totals / 10000).

use stewart_control::kinematics::{legs_and_jacobian, Geometry};
use stewart_control::{AnyController, ControlInput, Controller};

fn main() {
    let mut args = std::env::args().skip(1);
    let law = args.next().unwrap_or_default();
    let count: usize = match args.next().map(|n| n.parse()) {
        Some(Ok(n)) => n,
        _ => {
            eprintln!(
                "usage: update_instructions <pid|leg_pid_ff|pose_pid|computed_torque> <COUNT>"
            );
            std::process::exit(2);
        }
    };
    let Some((_, config)) = stewart_control::benchmark_laws::benchmark_laws()
        .into_iter()
        .find(|(name, _)| *name == law.as_str())
    else {
        let other = law.as_str();
        eprintln!("unknown law `{other}`: use pid, leg_pid_ff, pose_pid or computed_torque");
        std::process::exit(2);
    };
    let geometry = Geometry::default();
    // The inputs are computed before the timed loop in both runs (count 0 and count N).
    let inputs: Vec<ControlInput> = (0..10_000)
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
        .collect();
    let mut controller = AnyController::new(&config).expect("valid configuration");
    let mut sum = 0.0f32;
    for input in inputs.iter().cycle().take(count) {
        sum += std::hint::black_box(controller.update(std::hint::black_box(input)))[0];
    }
    println!("{law}: {count} updates, checksum {sum}");
}
