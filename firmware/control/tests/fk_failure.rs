//! When forward kinematics fails, the pose-space laws hold their last output, leave their loop
//! states alone, count the failure, and carry on once the lengths make sense again.

use stewart_control::computed_torque::{ComputedTorqueConfig, ComputedTorqueController};
use stewart_control::kinematics::{legs_and_jacobian, Geometry};
use stewart_control::pid::PidConfig;
use stewart_control::pose_pid::{PosePidConfig, PosePidController};
use stewart_control::{ControlInput, ControlLaw, Controller};

fn input(k: usize, measured: [f32; 6], reference: [f32; 6]) -> ControlInput {
    ControlInput {
        t_s: k as f32 * 0.001,
        measured_leg_m: measured,
        reference_leg_m: reference,
        measured_pose: None,
    }
}

fn legs(pose: [f32; 6]) -> [f32; 6] {
    legs_and_jacobian(&Geometry::default(), &pose).0.length_m
}

/// Legs 1 and 2 start next to each other on the base; 0.1 m and 0.5 m cannot both be true.
const IMPOSSIBLE: [f32; 6] = [0.1, 0.5, 0.28, 0.28, 0.28, 0.28];

fn good_measured() -> [f32; 6] {
    legs([0.0, 0.0, 0.25, 0.0, 0.0, 0.0])
}

fn good_reference() -> [f32; 6] {
    legs([0.0, 0.0, 0.251, 0.01, 0.0, 0.0])
}

/// Five good samples, then `bad` samples; every bad sample must repeat the last good output.
fn hold_through(controller: &mut impl Controller, bad: &[ControlInput]) {
    let mut last = [0.0; 6];
    for k in 0..5 {
        last = controller.update(&input(k, good_measured(), good_reference()));
    }
    assert!(last.iter().any(|v| v.abs() > 0.1), "{last:?}");
    for sample in bad {
        assert_eq!(controller.update(sample), last);
    }
}

#[test]
fn pose_pid_holds_its_output_and_counts_failures() {
    let mut controller =
        PosePidController::new(&PosePidConfig::new(2000.0, 1000.0, 1.0, 0.001)).unwrap();
    let mut twin = controller.clone();
    hold_through(
        &mut controller,
        &[
            input(5, IMPOSSIBLE, good_reference()),
            input(6, good_measured(), IMPOSSIBLE),
        ],
    );
    assert_eq!(controller.fk_failures(), 2);
    assert!(controller.last_fk_error().is_some());
    // The loop states were untouched: the next good sample gives what the twin gives after the
    // same good samples without the failures.
    for k in 0..5 {
        twin.update(&input(k, good_measured(), good_reference()));
    }
    assert_eq!(
        controller.update(&input(7, good_measured(), good_reference())),
        twin.update(&input(7, good_measured(), good_reference()))
    );
}

#[test]
fn computed_torque_holds_its_output_and_counts_failures() {
    let config = ComputedTorqueConfig::from_pid(&PidConfig::new(2000.0, 1000.0, 1.0, 0.001));
    let mut controller = ComputedTorqueController::new(&config).unwrap();
    let mut twin = controller.clone();
    // Only the reference legs go through forward kinematics in this law.
    hold_through(&mut controller, &[input(5, good_measured(), IMPOSSIBLE)]);
    assert_eq!(controller.fk_failures(), 1);
    for k in 0..5 {
        twin.update(&input(k, good_measured(), good_reference()));
    }
    assert_eq!(
        controller.update(&input(7, good_measured(), good_reference())),
        twin.update(&input(7, good_measured(), good_reference()))
    );
    assert!(controller.last_fk_error().is_some());
}
