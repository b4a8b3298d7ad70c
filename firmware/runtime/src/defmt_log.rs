//! The loop's events as defmt log lines, for the firmwares.

use stewart_protocol::Pacing;

use crate::controller_loop::{EventLog, LoopEvent};

/// Logs every [`LoopEvent`] with defmt: refusals, decode errors and stalls as warnings.
pub struct DefmtLog;

impl EventLog for DefmtLog {
    fn record(&mut self, event: LoopEvent) {
        match event {
            LoopEvent::UndecodableFrame { decode_code } => {
                defmt::warn!("undecodable frame (code {=u32})", decode_code)
            }
            LoopEvent::HandshakeAccepted { period_us, pacing } => defmt::info!(
                "handshake: period {=u32} us, {=str}",
                period_us,
                match pacing {
                    Pacing::Lockstep => "lockstep",
                    Pacing::RealTime => "real time",
                }
            ),
            LoopEvent::HandshakeRefused => defmt::warn!("handshake refused by the session"),
            LoopEvent::PeriodRefused(out_of_range) => defmt::warn!(
                "handshake refused: real-time period {=u32} us, the tick source counts at most {=u32} us",
                out_of_range.period_us,
                out_of_range.max_period_us
            ),
            LoopEvent::Reset => defmt::info!("reset: waiting for a handshake"),
            LoopEvent::Stall {
                silent_periods,
                stalls,
            } => defmt::warn!(
                "real time: no sample for {=u32} periods (stall {=u32} of this session)",
                silent_periods,
                stalls
            ),
            LoopEvent::ReplyNotEncodable { type_byte } => {
                defmt::error!("reply type {=u8} does not encode", type_byte)
            }
        }
    }
}
