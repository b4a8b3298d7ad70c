//! The scenario YAML schema of `ControllerConfig` (serde feature), parsed as the runner does.

use stewart_control::open_loop::{Interpolation, LegValues, OpenLoopConfig};
use stewart_control::pid::{AntiWindup, DerivativeSource, PidConfig, PidForm};
use stewart_control::ControllerConfig;

fn parse(yaml: &str) -> Result<ControllerConfig, serde_saphyr::Error> {
    serde_saphyr::from_str(yaml)
}

#[test]
fn pid_with_defaults() {
    let config = parse("kind: pid\nkp: 250\nki: 40\nkd: 1.5\nperiod_s: 0.005\n").unwrap();
    assert_eq!(
        config,
        ControllerConfig::Pid(PidConfig::new(250.0, 40.0, 1.5, 0.005))
    );
}

#[test]
fn pid_with_every_option() {
    let config = parse(
        "kind: pid\nkp: 1\nki: 2\nkd: 3\nperiod_s: 0.01\nform: algorithm1\n\
         anti_windup: {back_calculation: {gain: 50}}\nderivative: measurement\n\
         derivative_filter_tau_s: 0.002\noutput_limit_v: 24\n",
    )
    .unwrap();
    assert_eq!(
        config,
        ControllerConfig::Pid(PidConfig {
            form: PidForm::Algorithm1,
            anti_windup: AntiWindup::BackCalculation { gain: 50.0 },
            derivative: DerivativeSource::Measurement,
            derivative_filter_tau_s: 0.002,
            output_limit_v: 24.0,
            ..PidConfig::new(1.0, 2.0, 3.0, 0.01)
        })
    );
    let clamp = parse("{kind: pid, kp: 1, ki: 2, kd: 3, period_s: 0.01, anti_windup: clamp}");
    assert!(matches!(
        clamp.unwrap(),
        ControllerConfig::Pid(PidConfig {
            anti_windup: AntiWindup::Clamp,
            ..
        })
    ));
}

#[test]
fn open_loop_sources() {
    let constant = parse("kind: open_loop\nsource: constant\nvoltage_v: 1.0\n").unwrap();
    assert_eq!(
        constant,
        ControllerConfig::OpenLoop(OpenLoopConfig::Constant {
            voltage_v: LegValues([1.0; 6])
        })
    );
    let step = parse(
        "kind: open_loop\nsource: step\ntime_s: 0.5\nbefore_v: 0\nafter_v: [1, 2, 3, 4, 5, 6]\n",
    )
    .unwrap();
    assert_eq!(
        step,
        ControllerConfig::OpenLoop(OpenLoopConfig::Step {
            time_s: 0.5,
            before_v: LegValues([0.0; 6]),
            after_v: LegValues([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
        })
    );
    let leg = "[{t_s: 0, voltage_v: 0}, {t_s: 1, voltage_v: 2}]";
    let schedule = parse(&format!(
        "kind: open_loop\nsource: schedule\ninterpolation: linear\nlegs: [{leg}, {leg}, {leg}, {leg}, {leg}, {leg}]\n"
    ))
    .unwrap();
    let ControllerConfig::OpenLoop(OpenLoopConfig::Schedule {
        interpolation,
        legs,
    }) = schedule
    else {
        panic!("not a schedule: {schedule:?}");
    };
    assert_eq!(interpolation, Interpolation::Linear);
    assert_eq!(legs[5].points().len(), 2);
    assert_eq!(legs[5].points()[1].voltage_v, 2.0);
}

#[test]
fn bad_input_is_an_error_that_names_the_problem() {
    for (yaml, needle) in [
        (
            "kind: pid\nkp: 1\nki: 1\nkd: 1\nperiod_s: 0.01\nkpp: 3\n",
            "kpp",
        ),
        ("kind: pid\nkp: 1\nki: 1\nperiod_s: 0.01\n", "kd"),
        ("kind: pidd\nkp: 1\n", "pidd"),
        (
            "kind: pid\nkp: 1\nki: 1\nkd: 1\nperiod_s: 0.01\nform: eq22\n",
            "eq22",
        ),
        (
            "kind: open_loop\nsource: constant\nvoltage_v: [1, 2]\n",
            "six",
        ),
    ] {
        let error = parse(yaml).expect_err(yaml).to_string();
        assert!(error.contains(needle), "{yaml:?} gave {error}");
    }
    let nine = "[".to_owned() + &["{t_s: 0, voltage_v: 0}"; 9].join(", ") + "]";
    let legs = [nine.as_str(); 6].join(", ");
    let error = parse(&format!(
        "kind: open_loop\nsource: schedule\nlegs: [{legs}]\n"
    ))
    .expect_err("nine breakpoints")
    .to_string();
    assert!(error.contains("at most 8"), "{error}");
}

#[test]
fn leg_pid_ff_keys_and_defaults() {
    use stewart_control::leg_pid_ff::LegPidFfConfig;
    let config = parse("kind: leg_pid_ff\nkp: 1\nki: 2\nkd: 3\nperiod_s: 0.001\n").unwrap();
    let ControllerConfig::LegPidFf(config) = config else {
        panic!("{config:?}")
    };
    assert_eq!(config.pid, PidConfig::new(1.0, 2.0, 3.0, 0.001));
    // K_b·2πn/p of the default actuator: 0.023462645 · 2π·5 / 0.004.
    assert!((config.back_emf_v_s_per_m - 184.275).abs() < 1e-3);
    assert_eq!(config.rate_filter_hz, 0.0);
    assert_eq!(config.hold_v, LegValues([0.0; 6]));
    let full = parse(
        "kind: leg_pid_ff\nkp: 1\nki: 2\nkd: 3\nperiod_s: 0.001\nback_emf_v_s_per_m: 100\n\
         rate_filter_hz: 20\nhold_v: [0.1, 0.1, 0.1, 0.2, 0.2, 0.2]\nanti_windup: clamp\n",
    )
    .unwrap();
    assert_eq!(
        full,
        ControllerConfig::LegPidFf(LegPidFfConfig {
            back_emf_v_s_per_m: 100.0,
            rate_filter_hz: 20.0,
            hold_v: LegValues([0.1, 0.1, 0.1, 0.2, 0.2, 0.2]),
            pid: PidConfig {
                anti_windup: AntiWindup::Clamp,
                ..config.pid
            },
        })
    );
    assert!(parse("kind: leg_pid_ff\nkp: 1\nki: 2\nkd: 3\nperiod_s: 0.001\nhold: 1\n").is_err());
}

#[test]
fn pose_pid_takes_one_gain_or_six_and_an_optional_geometry() {
    use stewart_control::kinematics::Geometry;
    use stewart_control::pose_pid::PosePidConfig;
    let simple = parse("kind: pose_pid\nkp: 20000\nki: 0\nkd: 40\nperiod_s: 0.001\n").unwrap();
    assert_eq!(
        simple,
        ControllerConfig::PosePid(PosePidConfig::new(20000.0, 0.0, 40.0, 0.001))
    );
    let per_axis = parse(
        "kind: pose_pid\nkp: [1, 2, 3, 4, 5, 6]\nki: 0\nkd: 0\nperiod_s: 0.001\ngeometry:\n  \
         base_joints_m: [[0.2, 0, 0], [0, 0.2, 0], [-0.2, 0, 0], [0, -0.2, 0], [0.1, 0.1, 0], [-0.1, -0.1, 0]]\n  \
         platform_joints_m: [[0.1, 0, 0], [0, 0.1, 0], [-0.1, 0, 0], [0, -0.1, 0], [0.05, 0.05, 0], [-0.05, -0.05, 0]]\n",
    )
    .unwrap();
    let ControllerConfig::PosePid(per_axis) = per_axis else {
        panic!()
    };
    assert_eq!(per_axis.pid.kp, LegValues([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
    assert_eq!(per_axis.geometry.base_joints_m[1], [0.0, 0.2, 0.0]);
    assert_ne!(per_axis.geometry, Geometry::default());
    // Five joints are an error, not a silently shortened geometry.
    assert!(parse(
        "kind: pose_pid\nkp: 1\nki: 0\nkd: 0\nperiod_s: 0.001\ngeometry:\n  \
         base_joints_m: [[0.2, 0, 0], [0, 0.2, 0], [-0.2, 0, 0], [0, -0.2, 0], [0.1, 0.1, 0]]\n  \
         platform_joints_m: [[0.1, 0, 0], [0, 0.1, 0], [-0.1, 0, 0], [0, -0.1, 0], [0.05, 0.05, 0], [-0.05, -0.05, 0]]\n"
    )
    .is_err());
}

#[test]
fn computed_torque_keys_and_defaults() {
    use stewart_control::actuator::ActuatorModel;
    use stewart_control::computed_torque::ComputedTorqueConfig;
    let config = parse("kind: computed_torque\nkp: 1\nki: 2\nkd: 3\nperiod_s: 0.001\n").unwrap();
    assert_eq!(
        config,
        ControllerConfig::ComputedTorque(ComputedTorqueConfig::from_pid(&PidConfig::new(
            1.0, 2.0, 3.0, 0.001
        )))
    );
    let tuned = parse(
        "kind: computed_torque\nkp: 1\nki: 2\nkd: 3\nperiod_s: 0.001\npayload_mass_kg: 6\n\
         platform_inertia_kg_m2: [0.1, 0.1, 0.2]\ngravity_m_s2: 9.81\nrate_filter_hz: 30\n\
         actuator: {resistance_ohm: 2.5, gear_ratio: 4}\n",
    )
    .unwrap();
    let ControllerConfig::ComputedTorque(tuned) = tuned else {
        panic!()
    };
    assert_eq!(tuned.payload_mass_kg, 6.0);
    assert_eq!(tuned.platform_inertia_kg_m2, [0.1, 0.1, 0.2]);
    assert_eq!(tuned.rate_filter_hz, 30.0);
    assert_eq!(
        tuned.actuator,
        ActuatorModel {
            resistance_ohm: 2.5,
            gear_ratio: 4.0,
            ..ActuatorModel::default()
        }
    );
    assert!(parse(
        "kind: computed_torque\nkp: 1\nki: 2\nkd: 3\nperiod_s: 0.001\nactuator: {ohms: 2}\n"
    )
    .is_err());
}

/// The laws that embed a PID, each with its required keys and one key of its own.
const PID_LAWS: [(&str, &str); 3] = [
    ("leg_pid_ff", "rate_filter_hz: 20"),
    (
        "pose_pid",
        "geometry:\n  base_joints_m: [[0.2, 0, 0], [0, 0.2, 0], [-0.2, 0, 0], [0, -0.2, 0], \
         [0.1, 0.1, 0], [-0.1, -0.1, 0]]\n  platform_joints_m: [[0.1, 0, 0], [0, 0.1, 0], \
         [-0.1, 0, 0], [0, -0.1, 0], [0.05, 0.05, 0], [-0.05, -0.05, 0]]",
    ),
    ("computed_torque", "payload_mass_kg: 6"),
];

/// A key that is neither a PID key nor the law's own is refused with serde's message (what the
/// runner turns into "file:line:column: unknown field …"), listing every key the law takes.
#[test]
fn each_pid_law_refuses_an_unknown_key_and_lists_all_its_keys() {
    for (kind, own) in PID_LAWS {
        let own_key = own.split(':').next().unwrap();
        let yaml = format!("kind: {kind}\nkp: 1\nki: 2\nkd: 3\nperiod_s: 0.001\n{own}\nkq: 3\n");
        let error = parse(&yaml).expect_err(kind).to_string();
        assert!(
            error.contains("unknown field `kq`, expected one of"),
            "{kind}: {error}"
        );
        for key in [
            "`kp`",
            "`period_s`",
            "`output_limit_v`",
            "`derivative_filter_tau_s`",
        ] {
            assert!(error.contains(key), "{kind}: {key} missing in {error}");
        }
        assert!(error.contains(&format!("`{own_key}`")), "{kind}: {error}");
        // The key really was the problem: without it the same mapping parses.
        parse(&yaml.replace("kq: 3\n", "")).unwrap_or_else(|e| panic!("{kind}: {e}"));
    }
}

/// Every optional PID key given at a law's level reaches the law's PID block, next to a key of the
/// law's own; a required PID key that is missing is named.
#[test]
fn each_pid_law_sends_the_pid_keys_to_its_pid() {
    let options = "form: algorithm1\nanti_windup: {back_calculation: {gain: 50}}\n\
                   derivative: measurement\nderivative_filter_tau_s: 0.002\noutput_limit_v: 24\n";
    let expected = PidConfig {
        form: PidForm::Algorithm1,
        anti_windup: AntiWindup::BackCalculation { gain: 50.0 },
        derivative: DerivativeSource::Measurement,
        derivative_filter_tau_s: 0.002,
        output_limit_v: 24.0,
        ..PidConfig::new(1.0, 2.0, 3.0, 0.001)
    };
    for (kind, own) in PID_LAWS {
        let yaml = format!("kind: {kind}\nkp: 1\nki: 2\nkd: 3\n{own}\nperiod_s: 0.001\n{options}");
        let pid = match parse(&yaml).unwrap_or_else(|e| panic!("{kind}: {e}")) {
            ControllerConfig::LegPidFf(config) => {
                assert_eq!(config.rate_filter_hz, 20.0);
                config.pid
            }
            ControllerConfig::PosePid(config) => {
                assert_eq!(config.pid.kp, LegValues([1.0; 6]));
                assert_eq!(config.pid.kd, LegValues([3.0; 6]));
                assert_eq!(config.geometry.base_joints_m[1], [0.0, 0.2, 0.0]);
                config.axis(4)
            }
            ControllerConfig::ComputedTorque(config) => {
                assert_eq!(config.payload_mass_kg, 6.0);
                config.pid
            }
            other => panic!("{kind} parsed as {other:?}"),
        };
        assert_eq!(pid, expected, "{kind}");

        let error = parse(&format!("kind: {kind}\nkp: 1\nkd: 3\nperiod_s: 0.001\n"))
            .expect_err(kind)
            .to_string();
        assert!(error.contains("missing field `ki`"), "{kind}: {error}");
        let error = parse(&format!(
            "kind: {kind}\nkp: 1\nki: 2\nkd: 3\nperiod_s: 0.001\nform: euler\n"
        ))
        .expect_err(kind)
        .to_string();
        assert!(error.contains("euler"), "{kind}: {error}");
    }
}
