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
