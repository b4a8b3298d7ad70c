//! `reset` returns every new law to the state right after construction: after a reset the outputs
//! equal those of a freshly built controller on the same inputs.

use stewart_control::computed_torque::ComputedTorqueConfig;
use stewart_control::kinematics::{legs_and_jacobian, Geometry};
use stewart_control::leg_pid_ff::LegPidFfConfig;
use stewart_control::pid::{AntiWindup, PidConfig};
use stewart_control::pose_pid::PosePidConfig;
use stewart_control::{AnyController, ControlInput, Controller, ControllerConfig};

fn inputs() -> Vec<ControlInput> {
    let geometry = Geometry::default();
    (0..50)
        .map(|k| {
            let t = k as f32 * 0.001;
            let reference = [0.001 * t, 0.0, 0.25 + 0.02 * t, 0.05 * t, 0.0, -0.03 * t];
            let measured = [0.0, 0.0, 0.25 + 0.01 * t, 0.02 * t, 0.0, 0.0];
            ControlInput {
                t_s: t,
                measured_leg_m: legs_and_jacobian(&geometry, &measured).0.length_m,
                reference_leg_m: legs_and_jacobian(&geometry, &reference).0.length_m,
                measured_pose: None,
            }
        })
        .collect()
}

#[test]
fn reset_equals_a_fresh_controller() {
    let pid = PidConfig {
        anti_windup: AntiWindup::Clamp,
        ..PidConfig::new(20000.0, 200000.0, 40.0, 0.001)
    };
    let configs = [
        ControllerConfig::LegPidFf(LegPidFfConfig {
            rate_filter_hz: 25.0,
            ..LegPidFfConfig::from_pid(&pid)
        }),
        ControllerConfig::PosePid(PosePidConfig::new(20000.0, 200000.0, 40.0, 0.001)),
        ControllerConfig::ComputedTorque(ComputedTorqueConfig::from_pid(&pid)),
    ];
    let inputs = inputs();
    for config in configs {
        let mut used = AnyController::new(&config).unwrap();
        let first: Vec<[f32; 6]> = inputs.iter().map(|i| used.update(i)).collect();
        used.reset();
        let again: Vec<[f32; 6]> = inputs.iter().map(|i| used.update(i)).collect();
        assert_eq!(first, again, "{:?}", config.kind());
        // The run is not trivially constant: the state matters.
        assert_ne!(first[1], first[40], "{:?}", config.kind());
    }
}
