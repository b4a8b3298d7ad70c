//! The controller side of the protocol as a state machine (PROTOCOL.md §5), shared by the QEMU
//! firmware, the board firmware and the runner's in-process `sim` target, so that all three run
//! the same code from message to voltages.

use crate::frame::DecodeError;
use crate::message::{
    Command, ErrorCode, ErrorReport, Handshake, HandshakeAck, Message, PlantPose, PlantSample,
};
use crate::sequence::{SequenceError, SequenceTracker};
use stewart_control::{AnyController, Controller};

/// Controller-side session: waits for a handshake, then answers every sample with a command.
#[derive(Debug, Clone, Default)]
pub struct ControllerSession {
    running: Option<Running>,
}

#[derive(Debug, Clone)]
struct Running {
    controller: AnyController,
    handshake_period_us: u32,
    pose_stream: bool,
    tracker: SequenceTracker,
    pose: Option<PlantPose>,
    last_command: Option<Command>,
}

impl ControllerSession {
    /// A session waiting for a handshake.
    pub const fn new() -> Self {
        ControllerSession { running: None }
    }

    /// True after a successful handshake (until a reset).
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// Loop period announced by the handshake, µs.
    pub fn period_us(&self) -> Option<u32> {
        self.running.as_ref().map(|r| r.handshake_period_us)
    }

    /// Handles one decoded message; returns the reply to send, if any. `clock_us` is a free
    /// running microsecond clock (wrapping) used to measure the controller's compute time.
    pub fn handle(&mut self, message: &Message, clock_us: impl FnMut() -> u32) -> Option<Message> {
        match message {
            Message::Handshake(handshake) => Some(self.open(handshake)),
            Message::Reset => {
                self.running = None;
                None
            }
            Message::PlantPose(pose) => {
                let running = self.running.as_mut()?;
                running.pose = Some(*pose);
                None
            }
            Message::PlantSample(sample) => Some(self.answer(sample, clock_us)),
            // An error report from the plant ends nothing by itself; the plant resets if needed.
            Message::Error(_) => None,
            Message::HandshakeAck(_) | Message::Command(_) => {
                Some(Message::Error(ErrorReport::new(
                    ErrorCode::UNEXPECTED_MESSAGE,
                    u32::from(message.type_byte()),
                )))
            }
        }
    }

    /// The reply to a frame that failed to decode: an `Error{DECODE_FAILED}` while running (so the
    /// plant may retransmit at once), nothing before the handshake (line noise at boot).
    pub fn handle_decode_error(&mut self, error: &DecodeError) -> Option<Message> {
        let report = match error {
            DecodeError::UnsupportedVersion { received } => ErrorReport::with_text(
                ErrorCode::UNSUPPORTED_VERSION,
                u32::from(*received),
                format_args!("{error}"),
            ),
            DecodeError::UnknownController(kind) => ErrorReport::with_text(
                ErrorCode::UNKNOWN_CONTROLLER,
                u32::from(*kind),
                format_args!("{error}"),
            ),
            _ if self.running.is_none() => return None,
            _ => ErrorReport::with_text(
                ErrorCode::DECODE_FAILED,
                error.code(),
                format_args!("{error}"),
            ),
        };
        Some(Message::Error(report))
    }

    fn open(&mut self, handshake: &Handshake) -> Message {
        self.running = None;
        match AnyController::new(&handshake.controller) {
            Ok(controller) => {
                let controller_kind = controller.kind();
                self.running = Some(Running {
                    controller,
                    handshake_period_us: handshake.period_us,
                    pose_stream: handshake.pose_stream,
                    tracker: SequenceTracker::new(),
                    pose: None,
                    last_command: None,
                });
                Message::HandshakeAck(HandshakeAck { controller_kind })
            }
            Err(error) => Message::Error(ErrorReport::with_text(
                ErrorCode::INVALID_CONFIG,
                0,
                format_args!("{error}"),
            )),
        }
    }

    fn answer(&mut self, sample: &PlantSample, mut clock_us: impl FnMut() -> u32) -> Message {
        let Some(running) = self.running.as_mut() else {
            return Message::Error(ErrorReport::new(
                ErrorCode::NOT_READY,
                u32::from(sample.sequence),
            ));
        };
        match running.tracker.observe(sample.sequence) {
            Ok(()) | Err(SequenceError::Gap { .. }) => {}
            Err(SequenceError::Duplicate { .. }) => {
                // A retransmitted sample: the command was lost. Resend it, do not step again.
                if let Some(command) = running.last_command {
                    return Message::Command(command);
                }
            }
            Err(SequenceError::OutOfOrder { .. }) => {
                return Message::Error(ErrorReport::new(
                    ErrorCode::STALE_SEQUENCE,
                    u32::from(sample.sequence),
                ));
            }
        }
        let pose = running
            .pose
            .filter(|pose| running.pose_stream && pose.sequence == sample.sequence);
        let input = sample.to_control_input(pose.as_ref());
        let start_us = clock_us();
        let voltages_v = running.controller.update(&input);
        let compute_time_us = clock_us().wrapping_sub(start_us);
        let command = Command::from_voltages(sample.sequence, &voltages_v, compute_time_us);
        running.last_command = Some(command);
        Message::Command(command)
    }
}
