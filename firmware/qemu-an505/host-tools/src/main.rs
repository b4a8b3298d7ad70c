//! `fw-probe`: plays the plant against the controller firmware over a TCP or Unix socket (QEMU's
//! UART chardev) and checks it, independently of the runner:
//!
//! 1. lockstep: handshake, then round trips whose commands must equal, bit for bit, what the host
//!    build of the same `ControllerSession` answers to the same samples;
//! 2. reset: after `Reset` a sample is refused (`NOT_READY`); after a new handshake the controller
//!    starts from a cleared state (its first command equals the first one of the first session);
//! 3. refusals: an invalid configuration and a real-time period the timer cannot count are
//!    refused with `INVALID_CONFIG`;
//! 4. pose stream: `PlantPose` + `PlantSample` pairs answered as the host session answers them;
//! 5. rate: lockstep round trips per second with the real frames (median over batches);
//! 6. real time: samples come once per period of wall-clock time; each is answered once, in
//!    order, as the host session answers it (the delay is reported).
//!
//! Exit status: 0 all checks passed, 1 a check failed, 2 bad arguments or no connection.

use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;
use std::os::unix::net::UnixStream;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use stewart_protocol::stewart_control::pid::PidConfig;
use stewart_protocol::stewart_control::{ControllerConfig, ControllerKind, LEG_COUNT};
use stewart_protocol::{
    encode_frame, Command, ControllerSession, ErrorCode, FrameDecoder, Handshake, HandshakeAck,
    Message, Pacing, PlantPose, PlantSample, MAX_FRAME_BYTES,
};

const USAGE: &str = "\
usage: fw-probe --connect HOST:PORT|unix:PATH [--round-trips N] [--realtime-periods N]

Plays the plant against the controller firmware on a TCP or Unix socket (for QEMU:
-chardev socket,id=plant,host=127.0.0.1,port=PORT,server=on,wait=on,nodelay=on -serial chardev:plant
or -chardev socket,id=plant,path=PATH,server=on,wait=on -serial chardev:plant)
and checks handshake, lockstep commands (bit for bit against the host build of the session), reset,
the lockstep round-trip rate and real-time pacing.

  --connect ADDRESS       where the firmware's UART listens: HOST:PORT or unix:PATH
                          (retried for 10 s)
  --round-trips N         lockstep round trips timed for the rate (default 2000)
  --realtime-periods N    real-time periods of 20 ms to check (default 100; 0 skips the check)";

/// Controller period of the probe's lockstep sessions, µs (the paper's UART loop runs at
/// 100–200 Hz; in lockstep the period only enters the controller's arithmetic).
const PERIOD_US: u32 = 10_000;
/// Controller period of the real-time check, µs: long enough that a 47-byte sample crosses
/// QEMU's one-byte-at-a-time UART (1–8 ms on a loaded host) well inside one period.
const REAL_TIME_PERIOD_US: u32 = 20_000;
/// Lockstep round trips compared with the host session.
const COMPARED_ROUND_TRIPS: u16 = 50;
/// Round trips per batch of the rate measurement.
const RATE_BATCH: usize = 100;
/// How long any single reply may take before the probe gives up.
const REPLY_TIMEOUT: Duration = Duration::from_secs(3);

struct Options {
    address: String,
    round_trips: usize,
    realtime_periods: u16,
}

fn parse_options() -> Result<Options, String> {
    let mut address = None;
    let mut round_trips = 2000;
    let mut realtime_periods = 100;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().ok_or_else(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--connect" => address = Some(value("--connect")?),
            "--round-trips" => {
                round_trips = value("--round-trips")?
                    .parse()
                    .map_err(|_| "--round-trips takes a whole number".to_string())?
            }
            "--realtime-periods" => {
                realtime_periods = value("--realtime-periods")?.parse().map_err(|_| {
                    "--realtime-periods takes a whole number up to 65535".to_string()
                })?
            }
            "-h" | "--help" => return Err(String::new()),
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    let address = address
        .ok_or_else(|| "--connect HOST:PORT or --connect unix:PATH is required".to_string())?;
    if round_trips < RATE_BATCH {
        return Err(format!("--round-trips must be at least {RATE_BATCH}"));
    }
    Ok(Options {
        address,
        round_trips,
        realtime_periods,
    })
}

fn main() -> ExitCode {
    let options = match parse_options() {
        Ok(options) => options,
        Err(message) => {
            if !message.is_empty() {
                eprintln!("fw-probe: {message}\n");
            }
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    let mut link = match PlantLink::connect(&options.address) {
        Ok(link) => link,
        Err(message) => {
            eprintln!("fw-probe: {message}");
            return ExitCode::from(2);
        }
    };
    match run_checks(&mut link, &options) {
        Ok(()) => {
            println!("fw-probe: all checks passed");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("fw-probe: FAILED: {message}");
            ExitCode::from(1)
        }
    }
}

fn run_checks(link: &mut PlantLink, options: &Options) -> Result<(), String> {
    let first_command = check_lockstep(link)?;
    check_reset(link, &first_command)?;
    check_refusals(link)?;
    check_pose_stream(link)?;
    measure_rate(link, options.round_trips)?;
    if options.realtime_periods > 0 {
        check_real_time(link, options.realtime_periods)?;
    }
    link.send(&Message::Reset)
}

/// The probe's controller: the paper's PID with gains that give non-trivial voltages.
fn probe_handshake(pacing: Pacing) -> Handshake {
    let period_us = match pacing {
        Pacing::Lockstep => PERIOD_US,
        Pacing::RealTime => REAL_TIME_PERIOD_US,
    };
    Handshake {
        period_us,
        pacing,
        pose_stream: false,
        controller: ControllerConfig::Pid(PidConfig::new(
            400.0,
            50.0,
            2.0,
            period_us as f32 * 1e-6,
        )),
    }
}

/// Sample k of a smooth synthetic trajectory with a tracking error on every leg.
fn probe_sample(k: u16) -> PlantSample {
    let t_s = f64::from(k) * f64::from(PERIOD_US) * 1e-6;
    let reference_leg_m: [f64; LEG_COUNT] =
        std::array::from_fn(|leg| 0.30 + 0.01 * (t_s * 2.0 + leg as f64).sin());
    let measured_leg_m: [f64; LEG_COUNT] = std::array::from_fn(|leg| {
        reference_leg_m[leg] - 0.002 * (t_s * 3.0 + 0.5 * leg as f64).cos()
    });
    PlantSample::from_si(k, t_s, &measured_leg_m, &reference_leg_m)
}

/// Opens a session on the firmware and on a host session; both must acknowledge the same way.
fn open_session(link: &mut PlantLink, pacing: Pacing) -> Result<ControllerSession, String> {
    open_session_with(link, probe_handshake(pacing))
}

fn open_session_with(
    link: &mut PlantLink,
    handshake: Handshake,
) -> Result<ControllerSession, String> {
    let handshake = Message::Handshake(handshake);
    let mut host = ControllerSession::new();
    let expected = host.handle(&handshake, || 0);
    link.send(&handshake)?;
    let reply = link.receive(REPLY_TIMEOUT)?;
    if Some(&reply) != expected.as_ref() {
        return Err(format!(
            "handshake answered with {reply:?}, the host session answers {expected:?}"
        ));
    }
    if !matches!(
        reply,
        Message::HandshakeAck(HandshakeAck {
            controller_kind: ControllerKind::Pid
        })
    ) {
        return Err(format!("handshake not acknowledged: {reply:?}"));
    }
    Ok(host)
}

/// One lockstep round trip: the firmware's command for sample k.
fn round_trip(link: &mut PlantLink, sample: PlantSample) -> Result<Command, String> {
    link.send(&Message::PlantSample(sample))?;
    match link.receive(REPLY_TIMEOUT)? {
        Message::Command(command) if command.sequence == sample.sequence => Ok(command),
        other => Err(format!(
            "sample {} answered with {other:?}",
            sample.sequence
        )),
    }
}

/// The host session's command for the same sample.
fn host_command(host: &mut ControllerSession, sample: PlantSample) -> Result<Command, String> {
    match host.handle(&Message::PlantSample(sample), || 0) {
        Some(Message::Command(command)) => Ok(command),
        other => Err(format!("host session answered {other:?}")),
    }
}

fn same_output(firmware: &Command, host: &Command) -> bool {
    firmware.sequence == host.sequence && firmware.voltage_mv == host.voltage_mv
}

fn check_lockstep(link: &mut PlantLink) -> Result<Command, String> {
    let mut host = open_session(link, Pacing::Lockstep)?;
    let mut first = None;
    let mut compute_time_us = Vec::new();
    for k in 0..COMPARED_ROUND_TRIPS {
        let sample = probe_sample(k);
        let command = round_trip(link, sample)?;
        let expected = host_command(&mut host, sample)?;
        if !same_output(&command, &expected) {
            return Err(format!(
                "sample {k}: firmware voltages {:?} mV, host session {:?} mV",
                command.voltage_mv, expected.voltage_mv
            ));
        }
        compute_time_us.push(u32::from(command.compute_time_us));
        first.get_or_insert(command);
    }
    println!(
        "lockstep: {COMPARED_ROUND_TRIPS} commands identical to the host session \
         (firmware compute time median {} us)",
        median(&mut compute_time_us)
    );
    first.ok_or_else(|| "no round trip made".to_string())
}

fn check_reset(link: &mut PlantLink, first_command: &Command) -> Result<(), String> {
    link.send(&Message::Reset)?;
    link.send(&Message::PlantSample(probe_sample(0)))?;
    match link.receive(REPLY_TIMEOUT)? {
        Message::Error(report) if report.code == ErrorCode::NOT_READY => {}
        other => return Err(format!("a sample after Reset was answered with {other:?}")),
    }
    open_session(link, Pacing::Lockstep)?;
    let command = round_trip(link, probe_sample(0))?;
    if !same_output(&command, first_command) {
        return Err(format!(
            "after Reset and a new handshake the first command is {:?} mV, the first session's \
             was {:?} mV: controller state survived the reset",
            command.voltage_mv, first_command.voltage_mv
        ));
    }
    println!("reset: refused samples until the next handshake, then started from a cleared state");
    Ok(())
}

/// A session with the pose stream: each sample is preceded by its `PlantPose`.
fn check_pose_stream(link: &mut PlantLink) -> Result<(), String> {
    let handshake = Handshake {
        pose_stream: true,
        ..probe_handshake(Pacing::Lockstep)
    };
    let mut host = open_session_with(link, handshake)?;
    for k in 0..COMPARED_ROUND_TRIPS {
        let t_s = f64::from(k) * 1e-2;
        let pose = Message::PlantPose(PlantPose::from_si(
            k,
            &[
                0.001 * t_s,
                -0.002 * t_s,
                0.25 + 0.01 * t_s,
                0.01,
                -0.02 * t_s,
                0.03,
            ],
        ));
        if host.handle(&pose, || 0).is_some() {
            return Err("the host session answered a PlantPose".to_string());
        }
        link.send(&pose)?;
        let sample = probe_sample(k);
        let command = round_trip(link, sample)?;
        let expected = host_command(&mut host, sample)?;
        if !same_output(&command, &expected) {
            return Err(format!(
                "pose stream, sample {k}: firmware {:?} mV, host session {:?} mV",
                command.voltage_mv, expected.voltage_mv
            ));
        }
    }
    println!(
        "pose stream: {COMPARED_ROUND_TRIPS} PlantPose + PlantSample pairs answered as the host \
         session answers them"
    );
    Ok(())
}

/// Handshakes the firmware must refuse, each leaving it waiting for a valid one.
fn check_refusals(link: &mut PlantLink) -> Result<(), String> {
    let mut invalid = probe_handshake(Pacing::Lockstep);
    if let ControllerConfig::Pid(pid) = &mut invalid.controller {
        pid.period_s = -1.0;
    }
    // Two seconds: more than SysTick's 24 bits count at the core clock of either board.
    let too_slow = Handshake {
        period_us: 2_000_000,
        ..probe_handshake(Pacing::RealTime)
    };
    for (what, handshake) in [
        ("an invalid PID", invalid),
        ("a 2 s real-time period", too_slow),
    ] {
        link.send(&Message::Handshake(handshake))?;
        match link.receive(REPLY_TIMEOUT)? {
            Message::Error(report) if report.code == ErrorCode::INVALID_CONFIG => {}
            other => {
                return Err(format!(
                    "a handshake with {what} was answered with {other:?}"
                ))
            }
        }
        link.send(&Message::PlantSample(probe_sample(0)))?;
        match link.receive(REPLY_TIMEOUT)? {
            Message::Error(report) if report.code == ErrorCode::NOT_READY => {}
            other => {
                return Err(format!(
                    "after refusing {what}, a sample was answered with {other:?}"
                ))
            }
        }
    }
    println!("refusals: an invalid PID and a real-time period beyond SysTick are refused");
    Ok(())
}

fn measure_rate(link: &mut PlantLink, round_trips: usize) -> Result<(), String> {
    open_session(link, Pacing::Lockstep)?;
    let mut latency_us = Vec::with_capacity(round_trips);
    let mut batch_rates = Vec::new();
    let mut batch_start = Instant::now();
    for i in 0..round_trips {
        let sample = probe_sample(i as u16);
        let start = Instant::now();
        round_trip(link, sample)?;
        latency_us.push(start.elapsed().as_micros() as u32);
        if (i + 1) % RATE_BATCH == 0 {
            batch_rates.push((RATE_BATCH as f64 / batch_start.elapsed().as_secs_f64()) as u32);
            batch_start = Instant::now();
        }
    }
    let p99_us = percentile(&mut latency_us, 0.99);
    println!(
        "rate: {} lockstep round trips/s (median of {} batches of {RATE_BATCH}; round trip \
         median {} us, p99 {p99_us} us; frames: sample {} B, command {} B)",
        median(&mut batch_rates),
        batch_rates.len(),
        median(&mut latency_us),
        encoded_len(&Message::PlantSample(probe_sample(0))),
        encoded_len(&Message::Command(Command::from_voltages(
            0,
            &[0.0; LEG_COUNT],
            0
        )))
    );
    Ok(())
}

fn check_real_time(link: &mut PlantLink, periods: u16) -> Result<(), String> {
    let mut host = open_session(link, Pacing::RealTime)?;
    let period = Duration::from_micros(u64::from(REAL_TIME_PERIOD_US));
    // The probe keeps wall-clock time, as the runner's real-time plant does: one sample per
    // period, whatever came back.
    let start = Instant::now();
    let mut sent_at = Vec::with_capacity(usize::from(periods));
    let mut commands = Vec::new();
    let mut arrivals = Vec::new();
    for k in 0..periods {
        link.collect_until(start + period * u32::from(k), &mut commands, &mut arrivals)?;
        sent_at.push(Instant::now());
        link.send(&Message::PlantSample(probe_sample(k)))?;
    }
    // Every sample is answered; on a loaded host QEMU's UART may still hold a backlog.
    let end = Instant::now() + REPLY_TIMEOUT;
    while commands.len() < usize::from(periods) && Instant::now() < end {
        link.collect_until(
            (Instant::now() + period).min(end),
            &mut commands,
            &mut arrivals,
        )?;
    }
    link.send(&Message::Reset)?;

    if commands.len() != usize::from(periods) {
        return Err(format!(
            "real time: {} commands for {periods} samples (the firmware answers every sample)",
            commands.len()
        ));
    }
    let mut latency_us = Vec::with_capacity(commands.len());
    for (index, (command, arrival)) in commands.iter().zip(&arrivals).enumerate() {
        if usize::from(command.sequence) != index {
            return Err(format!(
                "real time: command {index} answers sample {}: samples must be answered once \
                 each, in order",
                command.sequence
            ));
        }
        let expected = host_command(&mut host, probe_sample(command.sequence))?;
        if !same_output(command, &expected) {
            return Err(format!(
                "real time: sample {} answered with {:?} mV, host session {:?} mV",
                command.sequence, command.voltage_mv, expected.voltage_mv
            ));
        }
        let sent = sent_at[usize::from(command.sequence)];
        latency_us.push(arrival.saturating_duration_since(sent).as_micros() as u32);
    }
    // The delay is reported, not judged: it is the host's scheduling of QEMU's UART (one byte
    // per main-loop turn), not the firmware's, and it grows with the host's load.
    let in_time = latency_us
        .iter()
        .filter(|&&latency| latency < REAL_TIME_PERIOD_US)
        .count();
    let median_latency_us = median(&mut latency_us);
    println!(
        "real time: {periods} samples sent on the wall clock, each answered once and in order, \
         identical to the host session (delay median {median_latency_us} us, {in_time}/{periods} \
         within the {REAL_TIME_PERIOD_US} us period)"
    );
    Ok(())
}

fn encoded_len(message: &Message) -> usize {
    let mut frame = [0u8; MAX_FRAME_BYTES];
    encode_frame(message, &mut frame).unwrap_or(0)
}

fn median(values: &mut [u32]) -> u32 {
    percentile(values, 0.5)
}

fn percentile(values: &mut [u32], fraction: f64) -> u32 {
    if values.is_empty() {
        return 0;
    }
    values.sort_unstable();
    let index = ((values.len() - 1) as f64 * fraction).round() as usize;
    values[index]
}

/// The socket QEMU bridges the firmware's UART to: TCP (`HOST:PORT`) or Unix (`unix:PATH`).
enum ByteStream {
    Tcp(TcpStream),
    Unix(UnixStream),
}

impl ByteStream {
    fn connect(address: &str) -> std::io::Result<Self> {
        match address.strip_prefix("unix:") {
            Some(path) => UnixStream::connect(path).map(ByteStream::Unix),
            None => {
                let stream = TcpStream::connect(address)?;
                // Without it every small frame waits for Nagle's algorithm.
                stream.set_nodelay(true)?;
                Ok(ByteStream::Tcp(stream))
            }
        }
    }

    fn set_read_timeout(&self, timeout: Duration) -> std::io::Result<()> {
        match self {
            ByteStream::Tcp(stream) => stream.set_read_timeout(Some(timeout)),
            ByteStream::Unix(stream) => stream.set_read_timeout(Some(timeout)),
        }
    }

    fn read(&mut self, buffer: &mut [u8]) -> std::io::Result<usize> {
        match self {
            ByteStream::Tcp(stream) => stream.read(buffer),
            ByteStream::Unix(stream) => stream.read(buffer),
        }
    }

    fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        match self {
            ByteStream::Tcp(stream) => stream.write_all(bytes),
            ByteStream::Unix(stream) => stream.write_all(bytes),
        }
    }
}

/// The byte stream to the firmware's UART, framed with the protocol's codec.
struct PlantLink {
    stream: ByteStream,
    decoder: FrameDecoder,
    pending: Vec<Message>,
}

impl PlantLink {
    fn connect(address: &str) -> Result<Self, String> {
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            match ByteStream::connect(address) {
                Ok(stream) => {
                    return Ok(PlantLink {
                        stream,
                        decoder: FrameDecoder::new(),
                        pending: Vec::new(),
                    });
                }
                Err(error) if Instant::now() >= deadline => {
                    return Err(format!(
                        "cannot connect to {address}: {error} (is QEMU listening there?)"
                    ))
                }
                Err(_) => std::thread::sleep(Duration::from_millis(50)),
            }
        }
    }

    fn send(&mut self, message: &Message) -> Result<(), String> {
        let mut frame = [0u8; MAX_FRAME_BYTES];
        let len = encode_frame(message, &mut frame)
            .map_err(|error| format!("cannot encode {message:?}: {error:?}"))?;
        self.stream
            .write_all(&frame[..len])
            .map_err(|error| format!("write to the firmware: {error}"))
    }

    /// Reads until one message is decoded or `timeout` passes.
    fn receive(&mut self, timeout: Duration) -> Result<Message, String> {
        let deadline = Instant::now() + timeout;
        loop {
            if !self.pending.is_empty() {
                return Ok(self.pending.remove(0));
            }
            if !self.read_some(deadline)? {
                return Err(format!("no reply within {} ms", timeout.as_millis()));
            }
        }
    }

    /// Collects commands (and their arrival instants) until `deadline`; any other message fails.
    fn collect_until(
        &mut self,
        deadline: Instant,
        commands: &mut Vec<Command>,
        arrivals: &mut Vec<Instant>,
    ) -> Result<(), String> {
        loop {
            let now = Instant::now();
            for message in self.pending.drain(..) {
                match message {
                    Message::Command(command) => {
                        commands.push(command);
                        arrivals.push(now);
                    }
                    other => return Err(format!("real time: unexpected {other:?}")),
                }
            }
            if !self.read_some(deadline)? {
                return Ok(());
            }
        }
    }

    /// Reads what has arrived (waiting at most until `deadline`) into `pending`; false on timeout.
    fn read_some(&mut self, deadline: Instant) -> Result<bool, String> {
        let now = Instant::now();
        if now >= deadline {
            return Ok(false);
        }
        self.stream
            .set_read_timeout(deadline - now)
            .map_err(|error| format!("socket: {error}"))?;
        let mut buffer = [0u8; 512];
        let count = match self.stream.read(&mut buffer) {
            Ok(0) => return Err("the firmware closed the link (did QEMU exit?)".to_string()),
            Ok(count) => count,
            Err(error) if matches!(error.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return Ok(false)
            }
            Err(error) => return Err(format!("read from the firmware: {error}")),
        };
        for &byte in &buffer[..count] {
            match self.decoder.feed(byte) {
                Some(Ok(message)) => self.pending.push(message),
                Some(Err(error)) => {
                    return Err(format!("undecodable frame from the firmware: {error}"))
                }
                None => {}
            }
        }
        Ok(true)
    }
}
