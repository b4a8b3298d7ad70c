//! Controller targets: where the controller runs and how the runner talks to it. Every target
//! speaks `stewart-protocol` messages, so `sim`, `qemu` and `serial` see the same quantised
//! numbers. `sim` is in-process; `qemu` (the firmware in QEMU, [`qemu`]) and `serial` (a board,
//! [`serial`]) drive the firmware over a byte stream with the shared plant session of [`link`].

pub mod link;
pub mod qemu;
pub mod serial;
pub mod sim;
pub mod timing;

use std::fmt;
use std::io;
use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Arc;
use stewart_protocol::{Command, Handshake, HandshakeAck, PlantSample};

/// `--target` as given on the command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TargetSpec {
    /// The controller compiled for the host, in-process (parallel).
    Sim,
    /// The firmware ELF in `qemu-system-arm -M mps2-an505`.
    Qemu,
    /// A board on a serial port, e.g. `serial:/dev/ttyACM0`.
    Serial(PathBuf),
}

/// A `--target` that names no target (the text given).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown target `{0}`: use `sim`, `qemu` or `serial:<path>` (e.g. serial:/dev/ttyACM0)")]
pub struct UnknownTarget(pub String);

impl FromStr for TargetSpec {
    type Err = UnknownTarget;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text {
            "sim" => Ok(TargetSpec::Sim),
            "qemu" => Ok(TargetSpec::Qemu),
            _ => match text.strip_prefix("serial:") {
                Some(path) if !path.is_empty() => Ok(TargetSpec::Serial(PathBuf::from(path))),
                _ => Err(UnknownTarget(text.to_string())),
            },
        }
    }
}

impl fmt::Display for TargetSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TargetSpec::Sim => f.write_str("sim"),
            TargetSpec::Qemu => f.write_str("qemu"),
            TargetSpec::Serial(path) => write!(f, "serial:{}", path.display()),
        }
    }
}

impl TargetSpec {
    /// Whether several scenarios may run at once on this target (one QEMU per scenario; a
    /// serial port serves one scenario at a time).
    pub fn is_parallel(&self) -> bool {
        matches!(self, TargetSpec::Sim | TargetSpec::Qemu)
    }
}

/// Timing of one exchange as measured by the link (simulation-deterministic for `sim`; wall
/// clock, host side, for `qemu` and `serial`, so their recordings are not byte-reproducible).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExchangeTiming {
    /// Time between this sample and the previous one as the controller saw it, s (`sim`: the
    /// configured period; hardware: wall time between the two sends, 0 for the first sample).
    pub period_s: f64,
    /// Real-time pacing: how late the sample left against its schedule `start + k·T`, s
    /// (0 in lockstep).
    pub jitter_s: f64,
    /// Sample sent → command received, s (`sim`: 0; NaN for a real-time miss).
    pub round_trip_s: f64,
    /// Controller compute time reported in the command, s (`sim`: 0; NaN for a real-time miss).
    pub compute_s: f64,
    /// PlantSamples retransmitted since the handshake (cumulative).
    pub retransmissions: u32,
    /// Real-time samples whose command came too late, since the handshake (cumulative).
    pub misses: u32,
    /// Real time: commands that arrived after their sample's deadline, since the handshake
    /// (cumulative; received and superseded by a newer one or held).
    pub late_commands: u32,
    /// Real time: bytes of the samples sent so far, this one included, whose command had not
    /// arrived by this sample's deadline — how far behind the link fell (0 in lockstep).
    pub backlog_bytes: u32,
}

/// A command and how long it took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exchange {
    pub command: Command,
    pub timing: ExchangeTiming,
}

/// A failure of the link or the controller behind it (a target error: exit code 2). Each
/// message names the target and what to do.
#[derive(Debug, Clone, thiserror::Error)]
pub enum LinkError {
    /// The target cannot be used or did not start: QEMU or the firmware missing, the serial
    /// port absent, busy or refusing the settings, QEMU exiting at startup.
    #[error("{0}")]
    Unavailable(String),
    /// An OS call while setting the target up failed; `what` names it and the file.
    #[error("{what}: {source}")]
    Os {
        what: String,
        source: Arc<io::Error>,
    },
    /// The byte stream to the controller failed; `context` is the target's state (how QEMU
    /// ended, whether the serial port is still there).
    #[error("{what}: {source}{context}")]
    Stream {
        what: &'static str,
        source: Arc<io::Error>,
        context: String,
    },
    /// The controller did not answer within the protocol's timeouts (PROTOCOL.md §5.4).
    #[error("{0}")]
    Timeout(String),
    /// The handshake was refused or answered for another controller kind or protocol version.
    #[error("{0}")]
    Handshake(String),
    /// The controller answered a sample with an error report or a reply the protocol does not
    /// allow there.
    #[error("{0}")]
    Protocol(String),
    /// A message did not survive the frame codec.
    #[error("{0}")]
    Codec(String),
}

impl LinkError {
    /// An OS call `what` failed with `source`.
    pub fn os(what: String, source: impl Into<io::Error>) -> Self {
        LinkError::Os {
            what,
            source: Arc::new(source.into()),
        }
    }
}

/// The plant side of a plant ↔ controller connection.
pub trait ControllerLink {
    /// Opens a session: sends the handshake (period and controller configuration) and waits
    /// for the acknowledgement.
    fn handshake(&mut self, handshake: &Handshake) -> Result<HandshakeAck, LinkError>;
    /// Sends one sample and returns the controller's command for it.
    fn exchange(&mut self, sample: &PlantSample) -> Result<Exchange, LinkError>;
}

/// Everything needed to reach a target (from `--target`, `--baud`, `--firmware`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TargetOptions {
    pub spec: TargetSpec,
    /// Serial baud rate (`qemu`, `serial`).
    pub baud: u32,
    /// Firmware ELF (`qemu`).
    pub firmware: Option<PathBuf>,
    /// Where `qemu` writes each run's firmware log (`<dir>/<scenario>.firmware.defmt`).
    pub log_dir: PathBuf,
}

/// Checks, before any scenario runs, that the target can be used at all.
pub fn check_available(options: &TargetOptions) -> Result<(), LinkError> {
    match &options.spec {
        TargetSpec::Sim => Ok(()),
        TargetSpec::Qemu => qemu::check_available(options.firmware.as_deref()).map(|_| ()),
        TargetSpec::Serial(path) => serial::check_available(path),
    }
}

/// Connects to the target for the scenario `run_name` with sampling period `period_s`, in
/// lockstep v1 (`pipelined_origin_m` is `None`) or in the pipelined mode (PROTOCOL.md §13),
/// whose compact leg fields count from `pipelined_origin_m` (the stroke's shortest leg).
pub fn connect(
    options: &TargetOptions,
    period_s: f64,
    pipelined_origin_m: Option<f64>,
    run_name: &str,
) -> Result<Box<dyn ControllerLink>, LinkError> {
    let origin_um = pipelined_origin_m.map(stewart_protocol::quant::um_from_m);
    match &options.spec {
        TargetSpec::Sim => Ok(Box::new(sim::SimLink::with_mode(period_s, origin_um))),
        TargetSpec::Qemu => {
            let firmware = qemu::check_available(options.firmware.as_deref())?;
            let log = options.log_dir.join(format!("{run_name}.firmware.defmt"));
            let mut link = qemu::connect(&firmware, &log)?;
            link.set_pipelined(origin_um);
            Ok(Box::new(link))
        }
        TargetSpec::Serial(path) => {
            let mut link = serial::connect(path, options.baud)?;
            link.set_pipelined(origin_um);
            Ok(Box::new(link))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_specs_parse() {
        assert_eq!("sim".parse::<TargetSpec>(), Ok(TargetSpec::Sim));
        assert_eq!(
            "serial:/dev/ttyACM0".parse::<TargetSpec>(),
            Ok(TargetSpec::Serial("/dev/ttyACM0".into()))
        );
        assert!("serial:".parse::<TargetSpec>().is_err());
        assert!("board"
            .parse::<TargetSpec>()
            .unwrap_err()
            .to_string()
            .contains("serial:<path>"));
    }
}
