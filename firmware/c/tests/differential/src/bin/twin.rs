//! `stewart-c-twin --device <serial device> [--duration-s S]`: the digital twin (stewart-model)
//! in closed loop with a controller on a serial device — the C controller on a pty in the tests —
//! checked against the same loop with the Rust `ControllerSession` in-process (what the runner's
//! `sim` target runs).
//!
//! For each PID variant (eq. 21 + clamp; Algorithm 1 + derivative on measurement + filter +
//! back-calculation) the loop runs a 10 mm heave step from the paper's home pose (z = 0.25 m),
//! lockstep, like `scenarios/pid_step_heave.yaml`: per period the plant's encoder-quantised leg
//! lengths and the inverse kinematics of the reference go out as a PlantSample, the Command's
//! voltages are applied for one period (zero-order hold). Both loops must produce the same
//! commands at every sample (hence the same trajectory, bit for bit), and the step must be
//! tracked (final heave within 0.1 mm of the reference).
//!
//! Exit status: 0 all checks passed, 1 a check failed, 2 bad arguments or an I/O error.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::process::ExitCode;
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use stewart_model::{inverse_kinematics, Geometry, Integrator, Params, Plant};
use stewart_protocol::stewart_control::pid::{AntiWindup, DerivativeSource, PidConfig, PidForm};
use stewart_protocol::stewart_control::ControllerConfig;
use stewart_protocol::{
    encode_frame, Command, ControllerSession, FrameDecoder, Handshake, Message, Pacing,
    PlantSample, MAX_FRAME_BYTES,
};

/// Controller period of the step, s (1 kHz as in scenarios/pid_step_heave.yaml).
const PERIOD_S: f64 = 0.001;
/// Heave step of the reference, m, at `STEP_AT_S`.
const STEP_M: f64 = 0.01;
const STEP_AT_S: f64 = 0.1;
/// How long any reply may take.
const REPLY_TIMEOUT: Duration = Duration::from_secs(5);

/// Where the commands come from.
trait Controller {
    fn exchange(&mut self, message: &Message) -> Result<Option<Message>, String>;
}

/// The Rust controller side, in-process (the runner's `sim` target).
struct InProcess(ControllerSession);

impl Controller for InProcess {
    fn exchange(&mut self, message: &Message) -> Result<Option<Message>, String> {
        Ok(self.0.handle(message, || 0))
    }
}

/// A controller behind a serial device; a reader thread turns bytes into messages.
struct OnSerial {
    writer: File,
    replies: mpsc::Receiver<Result<Message, String>>,
}

impl OnSerial {
    fn open(path: &str) -> Result<Self, String> {
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|e| format!("cannot open {path}: {e}"))?;
        let mut reader = file
            .try_clone()
            .map_err(|e| format!("cannot clone the handle of {path}: {e}"))?;
        let (sender, replies) = mpsc::channel();
        thread::spawn(move || {
            let mut decoder = FrameDecoder::new();
            let mut buffer = [0u8; 512];
            loop {
                let n = match reader.read(&mut buffer) {
                    Ok(0) => return,
                    Ok(n) => n,
                    Err(e) => {
                        let _ = sender.send(Err(format!("read: {e}")));
                        return;
                    }
                };
                for &byte in &buffer[..n] {
                    let result = match decoder.feed(byte) {
                        Some(Ok(message)) => Ok(message),
                        Some(Err(error)) => Err(format!("undecodable reply: {error}")),
                        None => continue,
                    };
                    if sender.send(result).is_err() {
                        return;
                    }
                }
            }
        });
        Ok(OnSerial {
            writer: file,
            replies,
        })
    }
}

impl Controller for OnSerial {
    fn exchange(&mut self, message: &Message) -> Result<Option<Message>, String> {
        let mut frame = [0u8; MAX_FRAME_BYTES];
        let len = encode_frame(message, &mut frame).map_err(|e| format!("encode: {e}"))?;
        self.writer
            .write_all(&frame[..len])
            .map_err(|e| format!("write: {e}"))?;
        if matches!(message, Message::Reset) {
            return Ok(None);
        }
        match self.replies.recv_timeout(REPLY_TIMEOUT) {
            Ok(reply) => reply.map(Some),
            Err(_) => Err(format!("no reply within {REPLY_TIMEOUT:?}")),
        }
    }
}

/// What one closed-loop run produced.
struct Run {
    commands: Vec<Command>,
    final_pose: [f64; 6],
    round_trips_per_s: f64,
}

fn heave_step(
    duration_s: f64,
    controller: &ControllerConfig,
    link: &mut dyn Controller,
) -> Result<Run, String> {
    let params = Params::default();
    let geometry = Geometry::from_params(&params);
    let home = params.home.as_pose();
    let mut plant = Plant::new(
        &params,
        Integrator::Exponential,
        PERIOD_S / 4.0,
        home,
        [0.0; 6],
    )
    .map_err(|e| format!("plant: {e}"))?;
    let handshake = Message::Handshake(Handshake {
        period_us: (PERIOD_S * 1e6).round() as u32,
        pacing: Pacing::Lockstep,
        pose_stream: false,
        controller: controller.clone(),
    });
    match link.exchange(&handshake)? {
        Some(Message::HandshakeAck(_)) => {}
        other => return Err(format!("handshake answered with {other:?}")),
    }
    let periods = (duration_s / PERIOD_S).round() as u32;
    let mut commands = Vec::with_capacity(periods as usize + 1);
    let start = Instant::now();
    for k in 0..=periods {
        let t_s = f64::from(k) * PERIOD_S;
        let mut reference = home;
        if t_s >= STEP_AT_S {
            reference[2] += STEP_M;
        }
        let reference_leg_m = inverse_kinematics(&geometry, &reference).length_m;
        let outputs = plant.outputs();
        let sample = PlantSample::from_si(
            k as u16,
            t_s,
            &outputs.measured_leg_length_m,
            &reference_leg_m,
        );
        let command = match link.exchange(&Message::PlantSample(sample))? {
            Some(Message::Command(command)) if command.sequence == sample.sequence => command,
            other => return Err(format!("sample {k} answered with {other:?}")),
        };
        commands.push(command);
        if k < periods {
            plant
                .step(&command.voltages_v(), PERIOD_S)
                .map_err(|e| format!("plant diverged at t = {t_s} s: {e}"))?;
        }
    }
    link.exchange(&Message::Reset)?;
    Ok(Run {
        commands,
        final_pose: plant.outputs().pose,
        round_trips_per_s: f64::from(periods + 1) / start.elapsed().as_secs_f64(),
    })
}

fn variants() -> Vec<(&'static str, ControllerConfig)> {
    let eq21 = PidConfig {
        anti_windup: AntiWindup::Clamp,
        ..PidConfig::new(20000.0, 200000.0, 40.0, PERIOD_S as f32)
    };
    let algorithm1 = PidConfig {
        form: PidForm::Algorithm1,
        derivative: DerivativeSource::Measurement,
        derivative_filter_tau_s: 0.0005,
        anti_windup: AntiWindup::BackCalculation { gain: 200.0 },
        ..PidConfig::new(20000.0, 200000.0, 40.0, PERIOD_S as f32)
    };
    vec![
        ("eq21 + clamp", ControllerConfig::Pid(eq21)),
        (
            "algorithm1 + measurement derivative + filter + back-calculation",
            ControllerConfig::Pid(algorithm1),
        ),
    ]
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let mut device = None;
    let mut duration_s = 0.6;
    let mut i = 1;
    while i < args.len() {
        match (args[i].as_str(), args.get(i + 1)) {
            ("--device", Some(path)) => device = Some(path.clone()),
            ("--duration-s", Some(value)) => match value.parse::<f64>() {
                Ok(v) if v > STEP_AT_S => duration_s = v,
                _ => {
                    eprintln!("stewart-c-twin: --duration-s must be a number > {STEP_AT_S}");
                    return ExitCode::from(2);
                }
            },
            _ => {
                eprintln!("usage: stewart-c-twin --device <serial device> [--duration-s S]");
                return ExitCode::from(2);
            }
        }
        i += 2;
    }
    let Some(device) = device else {
        eprintln!("usage: stewart-c-twin --device <serial device> [--duration-s S]");
        return ExitCode::from(2);
    };
    let mut serial = match OnSerial::open(&device) {
        Ok(serial) => serial,
        Err(e) => {
            eprintln!("stewart-c-twin: {e}");
            return ExitCode::from(2);
        }
    };
    let mut failed = false;
    for (name, controller) in variants() {
        let sim = heave_step(
            duration_s,
            &controller,
            &mut InProcess(ControllerSession::new()),
        );
        let c = heave_step(duration_s, &controller, &mut serial);
        let (sim, c) = match (sim, c) {
            (Ok(sim), Ok(c)) => (sim, c),
            (sim, c) => {
                eprintln!(
                    "{name}: run failed: in-process {:?}, serial {:?}",
                    sim.err(),
                    c.err()
                );
                failed = true;
                continue;
            }
        };
        let differing = sim
            .commands
            .iter()
            .zip(&c.commands)
            .filter(|(a, b)| a.voltage_mv != b.voltage_mv || a.sequence != b.sequence)
            .count()
            + sim.commands.len().abs_diff(c.commands.len());
        let heave_error_m = (c.final_pose[2] - (0.25 + STEP_M)).abs();
        let saturated = c
            .commands
            .iter()
            .filter(|command| command.voltage_mv.iter().any(|mv| mv.abs() >= 11_999))
            .count();
        println!(
            "{name}: {} samples, {differing} commands differ from the in-process Rust session, \
             final heave {:.6} m (reference {:.6} m), {saturated} saturated samples, \
             {:.0} round trips/s over the device",
            c.commands.len(),
            c.final_pose[2],
            0.25 + STEP_M,
            c.round_trips_per_s
        );
        if differing != 0 || c.final_pose != sim.final_pose {
            eprintln!("{name}: FAIL: the serial controller does not reproduce the in-process run");
            failed = true;
        }
        if heave_error_m > 1e-4 {
            eprintln!("{name}: FAIL: final heave error {heave_error_m:.6} m > 0.1 mm");
            failed = true;
        }
    }
    if failed {
        ExitCode::from(1)
    } else {
        println!("stewart-c-twin: all checks passed");
        ExitCode::SUCCESS
    }
}
