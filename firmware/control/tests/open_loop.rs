//! Open-loop sources, the configuration codec and the enum dispatch.

use stewart_control::codec::{ConfigCodec, ConfigReader, ConfigWriter};
use stewart_control::open_loop::{
    Breakpoint, Interpolation, LegSchedule, LegValues, OpenLoopConfig, OpenLoopController,
    MAX_BREAKPOINTS,
};
use stewart_control::pid::{AntiWindup, DerivativeSource, PidConfig, PidController, PidForm};
use stewart_control::{
    AnyController, ControlInput, ControlLaw, Controller, ControllerConfig, ControllerKind,
    LEG_COUNT, MAX_CONFIG_BYTES,
};

fn at(t_s: f32) -> ControlInput {
    ControlInput {
        t_s,
        measured_leg_m: [0.25; LEG_COUNT],
        reference_leg_m: [0.3; LEG_COUNT],
        measured_pose: None,
    }
}

fn points(list: &[(f32, f32)]) -> LegSchedule {
    let points: Vec<Breakpoint> = list
        .iter()
        .map(|&(t_s, voltage_v)| Breakpoint { t_s, voltage_v })
        .collect();
    LegSchedule::new(&points).unwrap()
}

#[test]
fn constant_source_ignores_time_and_measurements() {
    let volts = [1.0, 0.5, 0.0, -0.5, -1.0, 2.0];
    let config = OpenLoopConfig::Constant {
        voltage_v: LegValues(volts),
    };
    let mut controller = OpenLoopController::new(&config).unwrap();
    for t in [0.0, 1.0, 100.0] {
        assert_eq!(controller.update(&at(t)), volts);
    }
}

#[test]
fn step_switches_at_its_time() {
    let config = OpenLoopConfig::Step {
        time_s: 0.5,
        before_v: LegValues([0.0; LEG_COUNT]),
        after_v: LegValues([1.0, 1.0, 1.0, -1.0, -1.0, 2.5]),
    };
    let mut controller = OpenLoopController::new(&config).unwrap();
    assert_eq!(controller.update(&at(0.4999)), [0.0; LEG_COUNT]);
    assert_eq!(
        controller.update(&at(0.5)),
        [1.0, 1.0, 1.0, -1.0, -1.0, 2.5]
    );
    assert_eq!(
        controller.update(&at(7.0)),
        [1.0, 1.0, 1.0, -1.0, -1.0, 2.5]
    );
}

#[test]
fn schedules_hold_or_interpolate_per_leg() {
    let shape = points(&[(0.0, 0.0), (1.0, 2.0), (2.0, -1.0)]);
    let other = points(&[(0.5, 3.0)]);
    let legs = [shape, other, shape, shape, shape, shape];
    let mut hold = OpenLoopController::new(&OpenLoopConfig::Schedule {
        interpolation: Interpolation::Hold,
        legs,
    })
    .unwrap();
    let mut linear = OpenLoopController::new(&OpenLoopConfig::Schedule {
        interpolation: Interpolation::Linear,
        legs,
    })
    .unwrap();
    // (t, hold, linear) for the three-point leg: before the first point its value, between
    // points hold the last or interpolate, after the last point its value.
    for (t, held, interpolated) in [
        (-1.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        (0.5, 0.0, 1.0),
        (1.0, 2.0, 2.0),
        (1.5, 2.0, 0.5),
        (2.0, -1.0, -1.0),
        (3.0, -1.0, -1.0),
    ] {
        let h = hold.update(&at(t));
        let l = linear.update(&at(t));
        assert_eq!(h[0], held, "hold at {t}");
        assert!(
            (l[0] - interpolated).abs() < 1e-6,
            "linear at {t}: {}",
            l[0]
        );
        assert_eq!(h[1], 3.0, "single-point leg is constant");
        assert_eq!(l[1], 3.0, "single-point leg is constant");
    }
}

#[test]
fn schedules_are_validated() {
    let too_many = vec![Breakpoint::default(); MAX_BREAKPOINTS + 1];
    assert!(LegSchedule::new(&too_many).is_none());
    let good = points(&[(0.0, 0.0), (1.0, 1.0)]);
    let mut legs = [good; LEG_COUNT];
    legs[3] = points(&[(0.0, 0.0), (0.0, 1.0)]);
    let error = OpenLoopController::new(&OpenLoopConfig::Schedule {
        interpolation: Interpolation::Hold,
        legs,
    })
    .unwrap_err();
    assert_eq!((error.field, error.index), ("legs", Some(3)));
    legs[3] = points(&[]);
    assert!(OpenLoopController::new(&OpenLoopConfig::Schedule {
        interpolation: Interpolation::Hold,
        legs
    })
    .is_err());
    let nan = OpenLoopConfig::Constant {
        voltage_v: LegValues([0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0]),
    };
    assert_eq!(OpenLoopController::new(&nan).unwrap_err().index, Some(2));
}

fn sample_configs() -> Vec<ControllerConfig> {
    let full: Vec<Breakpoint> = (0..MAX_BREAKPOINTS)
        .map(|j| Breakpoint {
            t_s: j as f32 * 0.25,
            voltage_v: j as f32 - 3.0,
        })
        .collect();
    vec![
        ControllerConfig::Pid(PidConfig::new(250.0, 40.0, 1.5, 0.005)),
        ControllerConfig::Pid(PidConfig {
            form: PidForm::Algorithm1,
            anti_windup: AntiWindup::BackCalculation { gain: 20.0 },
            derivative: DerivativeSource::Measurement,
            derivative_filter_tau_s: 0.001,
            ..PidConfig::new(-1.0, 0.0, 3.0, 0.01)
        }),
        ControllerConfig::OpenLoop(OpenLoopConfig::Constant {
            voltage_v: LegValues([1.0; 6]),
        }),
        ControllerConfig::OpenLoop(OpenLoopConfig::Step {
            time_s: 0.5,
            before_v: LegValues([0.0; 6]),
            after_v: LegValues([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
        }),
        ControllerConfig::OpenLoop(OpenLoopConfig::Schedule {
            interpolation: Interpolation::Linear,
            legs: [LegSchedule::new(&full).unwrap(); LEG_COUNT],
        }),
    ]
}

#[test]
fn configurations_survive_the_codec_and_fit_the_bound() {
    for config in sample_configs() {
        let mut buffer = [0u8; MAX_CONFIG_BYTES];
        let mut writer = ConfigWriter::new(&mut buffer);
        config.encode_body(&mut writer).unwrap();
        let len = writer.len();
        let decoded = ControllerConfig::decode_body(config.kind() as u8, &buffer[..len]).unwrap();
        assert_eq!(decoded, config);
        // Every strict prefix is rejected, never misread.
        for cut in 0..len {
            assert!(ControllerConfig::decode_body(config.kind() as u8, &buffer[..cut]).is_err());
        }
    }
    assert!(ControllerConfig::decode_body(99, &[]).is_err());
    // The PID body is 31 bytes as documented in PROTOCOL.md.
    let mut buffer = [0u8; 64];
    let mut writer = ConfigWriter::new(&mut buffer);
    PidConfig::new(1.0, 2.0, 3.0, 0.01)
        .encode(&mut writer)
        .unwrap();
    assert_eq!(writer.len(), 31);
    let mut reader = ConfigReader::new(&buffer[..31]);
    assert_eq!(
        PidConfig::decode(&mut reader).unwrap(),
        PidConfig::new(1.0, 2.0, 3.0, 0.01)
    );
}

#[test]
fn any_controller_runs_the_same_law_as_the_concrete_type() {
    let pid_config = PidConfig::new(250.0, 40.0, 1.5, 0.005);
    let mut direct = PidController::new(&pid_config).unwrap();
    let mut any = AnyController::new(&ControllerConfig::Pid(pid_config)).unwrap();
    assert_eq!(any.kind(), ControllerKind::Pid);
    for k in 0..20 {
        let input = at(k as f32 * 0.005);
        assert_eq!(any.update(&input), direct.update(&input));
    }
    assert_eq!(ControllerKind::from_wire(2), Some(ControllerKind::OpenLoop));
    assert_eq!(ControllerKind::OpenLoop.name(), "open_loop");
    assert_eq!(ControllerKind::from_wire(0), None);
    let bad = ControllerConfig::Pid(PidConfig::new(1.0, 1.0, 1.0, -1.0));
    assert_eq!(AnyController::new(&bad).unwrap_err().field, "period_s");
}
