//! The four control laws with the suite's gains (kp 20 000, ki 200 000, kd 40 V per m of leg,
//! 1 kHz, clamped integrator), as the host benchmark, the instruction-count example and the
//! Cortex-M33 instruction counter (`m33-count/`) all time them.

use crate::computed_torque::ComputedTorqueConfig;
use crate::leg_pid_ff::LegPidFfConfig;
use crate::pid::{AntiWindup, PidConfig};
use crate::pose_pid::PosePidConfig;
use crate::ControllerConfig;

/// `(name, configuration)` of pid, leg_pid_ff, pose_pid and computed_torque, in that order.
pub fn benchmark_laws() -> [(&'static str, ControllerConfig); 4] {
    let pid = PidConfig {
        anti_windup: AntiWindup::Clamp,
        ..PidConfig::new(20000.0, 200000.0, 40.0, 0.001)
    };
    let pose_pid = PosePidConfig::new(20000.0, 200000.0, 40.0, 0.001);
    [
        ("pid", ControllerConfig::Pid(pid)),
        (
            "leg_pid_ff",
            ControllerConfig::LegPidFf(LegPidFfConfig::from_pid(&pid)),
        ),
        (
            "pose_pid",
            ControllerConfig::PosePid(PosePidConfig {
                pid: PidConfig {
                    anti_windup: AntiWindup::Clamp,
                    ..pose_pid.pid
                },
                ..pose_pid
            }),
        ),
        (
            "computed_torque",
            ControllerConfig::ComputedTorque(ComputedTorqueConfig::from_pid(&pid)),
        ),
    ]
}
