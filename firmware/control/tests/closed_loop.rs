//! Every law in closed loop with the plant model (`stewart-model`): where a law should track
//! better than the paper's PID, it must.

#![allow(clippy::needless_range_loop)]

mod common;

use common::{run_closed_loop, RunStats};
use stewart_control::computed_torque::ComputedTorqueConfig;
use stewart_control::leg_pid_ff::LegPidFfConfig;
use stewart_control::open_loop::LegValues;
use stewart_control::pid::{AntiWindup, PidConfig};
use stewart_control::pose_pid::PosePidConfig;
use stewart_control::ControllerConfig;

const PERIOD_S: f64 = 0.001;

/// The suite's PID (scenarios/pid_step_heave.yaml).
fn pid() -> PidConfig {
    PidConfig {
        anti_windup: AntiWindup::Clamp,
        ..PidConfig::new(20000.0, 200000.0, 40.0, PERIOD_S as f32)
    }
}

fn laws() -> [(&'static str, ControllerConfig); 4] {
    [
        ("pid", ControllerConfig::Pid(pid())),
        (
            "leg_pid_ff",
            ControllerConfig::LegPidFf(LegPidFfConfig {
                rate_filter_hz: 25.0,
                ..LegPidFfConfig::from_pid(&pid())
            }),
        ),
        (
            "pose_pid",
            ControllerConfig::PosePid(PosePidConfig {
                pid: PidConfig {
                    anti_windup: AntiWindup::Clamp,
                    ..PosePidConfig::new(20000.0, 200000.0, 40.0, PERIOD_S as f32).pid
                },
                ..PosePidConfig::new(20000.0, 200000.0, 40.0, PERIOD_S as f32)
            }),
        ),
        (
            "computed_torque",
            ControllerConfig::ComputedTorque(ComputedTorqueConfig::from_pid(&pid())),
        ),
    ]
}

fn heave_sine(t_s: f64) -> [f64; 6] {
    let z = 0.25 + 0.005 * (2.0 * std::f64::consts::PI * 2.0 * t_s).sin();
    [0.0, 0.0, z, 0.0, 0.0, 0.0]
}

fn six_dof(t_s: f64) -> [f64; 6] {
    let w = 2.0 * std::f64::consts::PI * t_s;
    [
        0.01 * (w * 0.5).sin(),
        0.01 * (w * 0.7).cos() - 0.01,
        0.25 + 0.005 * (w * 1.5).sin(),
        0.03 * (w * 1.0).sin(),
        0.02 * (w * 0.8).sin(),
        0.05 * (w * 0.6).sin(),
    ]
}

fn run_all(reference: fn(f64) -> [f64; 6]) -> Vec<(&'static str, RunStats)> {
    laws()
        .into_iter()
        .map(|(name, config)| {
            let stats = run_closed_loop(&config, reference, PERIOD_S, 2.0, 0.5, false);
            eprintln!("{name:16} {stats:?}");
            (name, stats)
        })
        .collect()
}

#[test]
fn feedforward_laws_track_a_heave_sine_better_than_pid() {
    let results = run_all(heave_sine);
    let rms = |name: &str| {
        results
            .iter()
            .find(|r| r.0 == name)
            .unwrap()
            .1
            .rms_leg_error_m
    };
    assert!(
        rms("leg_pid_ff") < 0.8 * rms("pid"),
        "leg_pid_ff {} vs pid {}",
        rms("leg_pid_ff"),
        rms("pid")
    );
    assert!(
        rms("computed_torque") < 0.5 * rms("pid"),
        "computed_torque {} vs pid {}",
        rms("computed_torque"),
        rms("pid")
    );
    assert!(rms("computed_torque") < rms("leg_pid_ff"));
    // With the same gains on every axis and a pure heave, the pose PID is the leg PID.
    assert!(
        (rms("pose_pid") / rms("pid") - 1.0).abs() < 0.02,
        "pose_pid {} vs pid {}",
        rms("pose_pid"),
        rms("pid")
    );
}

#[test]
fn feedforward_laws_track_a_six_dof_motion_better_than_pid() {
    let results = run_all(six_dof);
    let rms = |name: &str| {
        results
            .iter()
            .find(|r| r.0 == name)
            .unwrap()
            .1
            .rms_leg_error_m
    };
    assert!(rms("leg_pid_ff") < rms("pid"));
    assert!(rms("computed_torque") < 0.5 * rms("pid"));
}

fn pose_pid(kp: [f32; 6], ki: [f32; 6], kd: f32) -> ControllerConfig {
    let mut config = PosePidConfig::new(0.0, 0.0, kd, PERIOD_S as f32);
    config.pid.anti_windup = AntiWindup::Clamp;
    config.pid.kp = LegValues(kp);
    config.pid.ki = LegValues(ki);
    ControllerConfig::PosePid(config)
}

/// Without an integral, equal axis gains make `J·K·e_pose = K·e_leg`: the pose PID is the leg PID.
/// With the integral (which lives in pose space, mapped by the current J) it stays within 25 %.
/// Its use is per-axis tuning: doubled rotational gains track the orientation better than the
/// leg PID can with one gain for all legs.
#[test]
fn pose_pid_equals_leg_pid_to_first_order_and_tunes_axes_separately() {
    let pd = |ki: f32| {
        ControllerConfig::Pid(PidConfig {
            anti_windup: AntiWindup::Clamp,
            ..PidConfig::new(20000.0, ki, 40.0, PERIOD_S as f32)
        })
    };
    let leg = run_closed_loop(&pd(0.0), six_dof, PERIOD_S, 2.0, 0.5, false);
    let pose = run_closed_loop(
        &pose_pid([20000.0; 6], [0.0; 6], 40.0),
        six_dof,
        PERIOD_S,
        2.0,
        0.5,
        false,
    );
    eprintln!("PD: leg {leg:?}\npose {pose:?}");
    assert!((pose.rms_leg_error_m / leg.rms_leg_error_m - 1.0).abs() < 0.01);

    let leg = run_closed_loop(&pd(200000.0), six_dof, PERIOD_S, 2.0, 0.5, false);
    let pose = run_closed_loop(
        &pose_pid([20000.0; 6], [200000.0; 6], 40.0),
        six_dof,
        PERIOD_S,
        2.0,
        0.5,
        false,
    );
    assert!(
        pose.rms_leg_error_m < 1.25 * leg.rms_leg_error_m,
        "{pose:?} vs {leg:?}"
    );

    let k = 20000.0;
    let i = 200000.0;
    let tuned = run_closed_loop(
        &pose_pid(
            [k, k, k, 2.0 * k, 2.0 * k, 2.0 * k],
            [i, i, i, 2.0 * i, 2.0 * i, 2.0 * i],
            40.0,
        ),
        six_dof,
        PERIOD_S,
        2.0,
        0.5,
        false,
    );
    eprintln!("tuned {tuned:?}");
    for axis in 3..6 {
        assert!(
            tuned.rms_pose_error[axis] < 0.8 * leg.rms_pose_error[axis],
            "axis {axis}: {} vs {}",
            tuned.rms_pose_error[axis],
            leg.rms_pose_error[axis]
        );
    }
}

/// The pose stream replaces forward kinematics of the measured legs; the loop is the same to the
/// measurement's resolution.
#[test]
fn pose_pid_with_the_pose_stream_matches_pose_pid_on_forward_kinematics() {
    let config = laws()[2].1.clone();
    let fk = run_closed_loop(&config, six_dof, PERIOD_S, 1.0, 0.3, false);
    let stream = run_closed_loop(&config, six_dof, PERIOD_S, 1.0, 0.3, true);
    eprintln!("fk {fk:?}\nstream {stream:?}");
    assert!((fk.rms_leg_error_m - stream.rms_leg_error_m).abs() < 0.1 * fk.rms_leg_error_m);
}
