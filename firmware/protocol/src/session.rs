//! The controller side of the protocol as a state machine (PROTOCOL.md §5), shared by the QEMU
//! firmware, the board firmware and the runner's in-process `sim` target, so that all three run
//! the same code from message to voltages.

use crate::frame::DecodeError;
use crate::message::{
    Command, ErrorCode, ErrorReport, Handshake, HandshakeAck, Message, PlantPose, PlantSample,
};
use crate::pipelined::{self, CompactCommand, CompactSample};
use crate::quant;
use crate::sequence::{SequenceError, SequenceTracker};
use stewart_control::{AnyController, ControlInput, Controller, LEG_COUNT};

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
    /// Set by a version-2 handshake (PROTOCOL.md §13).
    pipelined: Option<Pipelined>,
}

/// What a pipelined session keeps between compact samples (PROTOCOL.md §13.5).
#[derive(Debug, Clone)]
struct Pipelined {
    leg_origin_um: i32,
    /// The last reference received for each leg, µm (`None` until its first one).
    reference_um: [Option<i32>; LEG_COUNT],
    /// The last accepted sequence and the sample count it stands for (`None` before the first).
    last: Option<(u8, u32)>,
    last_command: Option<CompactCommand>,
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
            Message::PipelinedHandshake(handshake) => {
                Some(self.open_pipelined(&handshake.base, handshake.leg_origin_um))
            }
            Message::CompactSample(sample) => Some(self.answer_compact(sample, clock_us)),
            // An error report from the plant ends nothing by itself; the plant resets if needed.
            Message::Error(_) => None,
            Message::HandshakeAck(_)
            | Message::Command(_)
            | Message::PipelinedAck(_)
            | Message::CompactCommand(_) => Some(Message::Error(ErrorReport::new(
                ErrorCode::UNEXPECTED_MESSAGE,
                u32::from(message.type_byte()),
            ))),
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

    /// A version-2 handshake: as [`Self::open`], in the pipelined mode, acknowledged with a
    /// version-2 ack.
    fn open_pipelined(&mut self, handshake: &Handshake, leg_origin_um: i32) -> Message {
        match self.open(handshake) {
            Message::HandshakeAck(ack) => {
                if let Some(running) = self.running.as_mut() {
                    running.pipelined = Some(Pipelined {
                        leg_origin_um,
                        reference_um: [None; LEG_COUNT],
                        last: None,
                        last_command: None,
                    });
                }
                Message::PipelinedAck(ack)
            }
            refused => refused,
        }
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
                    pipelined: None,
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

    /// A compact sample (PROTOCOL.md §13.5): the sequence is classified modulo 252, the
    /// reference of leg `sequence mod 6` is stored, and the law runs on the measured legs, the
    /// stored references and the time `k · period_us`.
    fn answer_compact(
        &mut self,
        sample: &CompactSample,
        mut clock_us: impl FnMut() -> u32,
    ) -> Message {
        let sequence = sample.sequence;
        let Some(running) = self.running.as_mut() else {
            return Message::Error(ErrorReport::new(ErrorCode::NOT_READY, u32::from(sequence)));
        };
        let period_us = running.handshake_period_us;
        let Some(state) = running.pipelined.as_mut() else {
            // A compact sample in a lockstep-v1 session: the two sides disagree on the mode.
            return Message::Error(ErrorReport::new(
                ErrorCode::UNEXPECTED_MESSAGE,
                u32::from(crate::message::message_type::COMPACT_SAMPLE),
            ));
        };
        let count = match state.last {
            None => u32::from(sequence),
            Some((last, _)) if last == sequence => {
                if let Some(command) = state.last_command {
                    return Message::CompactCommand(command);
                }
                u32::from(sequence)
            }
            Some((last, count)) if pipelined::is_newer(sequence, last) => {
                count.wrapping_add(u32::from(pipelined::steps_between(last, sequence)))
            }
            Some(_) => {
                return Message::Error(ErrorReport::new(
                    ErrorCode::STALE_SEQUENCE,
                    u32::from(sequence),
                ))
            }
        };
        state.last = Some((sequence, count));
        let origin = state.leg_origin_um;
        let leg = pipelined::reference_leg(sequence);
        state.reference_um[leg] = Some(origin + sample.reference_offset_um as i32);
        let measured_um: [i32; LEG_COUNT] =
            core::array::from_fn(|i| origin + sample.measured_offset_um[i] as i32);
        let input = ControlInput {
            t_s: quant::s_f32_from_us(count.wrapping_mul(period_us)),
            measured_leg_m: measured_um.map(quant::m_f32_from_um),
            reference_leg_m: core::array::from_fn(|i| {
                quant::m_f32_from_um(state.reference_um[i].unwrap_or(measured_um[i]))
            }),
            measured_pose: None,
        };
        let start_us = clock_us();
        let voltages_v = running.controller.update(&input);
        let compute_time_us = clock_us().wrapping_sub(start_us);
        let command = CompactCommand::from_voltages(sequence, &voltages_v, compute_time_us);
        state.last_command = Some(command);
        Message::CompactCommand(command)
    }

    fn answer(&mut self, sample: &PlantSample, mut clock_us: impl FnMut() -> u32) -> Message {
        let Some(running) = self.running.as_mut() else {
            return Message::Error(ErrorReport::new(
                ErrorCode::NOT_READY,
                u32::from(sample.sequence),
            ));
        };
        if running.pipelined.is_some() {
            // A lockstep-v1 sample in a pipelined session.
            return Message::Error(ErrorReport::new(
                ErrorCode::UNEXPECTED_MESSAGE,
                u32::from(crate::message::message_type::PLANT_SAMPLE),
            ));
        }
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
