//! Leg-space PID with a velocity feed-forward from the reference (`kind: leg_pid_ff`).
//!
//! Per leg i, the paper's PID on the leg error (see [`crate::pid`]) plus
//! `u_ff,i = K_emf·ṙ_i + V_hold,i`, added before the saturation:
//! - `K_emf = K_b·2πn/p` (V·s/m) is the back-EMF reflected to the leg (eqs. 8–9): at a steady leg
//!   speed `ṙ` the motor needs this voltage just to cancel its own back-EMF, which the PID would
//!   otherwise have to build up from a tracking error;
//! - `ṙ_i` is the reference leg rate, estimated from successive reference leg lengths
//!   ([`crate::reference_rate`], raw differences or a tracking filter);
//! - `V_hold,i` is an optional static term, e.g. the hold voltage at home (gravity), so the
//!   integral does not have to carry it.
//!
//! The resistive part of a moving leg (`R·(N_a/K_a)/(K_t/K_a)·ṙ`, about 1 V per m/s with the
//! default actuator, against 184 V per m/s of back-EMF) and all inertia are left to the PID;
//! `computed_torque` models them.

use crate::actuator::ActuatorModel;
use crate::codec::{CodecError, ConfigCodec, ConfigReader, ConfigWriter};
use crate::open_loop::LegValues;
use crate::pid::{decode_options, ChannelState, PidConfig, PidController};
use crate::reference_rate::ReferenceRate;
use crate::{ConfigError, ControlInput, ControlLaw, Controller, LEG_COUNT};

/// Encoded size of [`LegPidFfConfig`] in a handshake, bytes (PROTOCOL.md §6.3).
pub const ENCODED_BYTES: usize = 31 + 4 + 4 + 6 * 4;

/// The keys of `kind: leg_pid_ff` in YAML: [`crate::pid::PID_KEYS`], then the feed-forward's.
pub const KEYS: [&str; 12] =
    crate::pid::pid_keys_then(["back_emf_v_s_per_m", "rate_filter_hz", "hold_v"]);

/// Configuration of [`LegPidFfController`]: the PID of `kind: pid` plus the feed-forward. In
/// YAML the PID's keys sit next to the feed-forward's ([`KEYS`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct LegPidFfConfig {
    /// The feedback on the leg error.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub pid: PidConfig,
    /// Feed-forward gain `K_b·2πn/p`, V·s/m; default that of the default actuator
    /// (0.023463 V·s/rad · 2π·5 / 0.004 m = 184.3 V·s/m).
    pub back_emf_v_s_per_m: f32,
    /// Bandwidth of the reference-rate filter, Hz; 0 (default) uses raw differences.
    pub rate_filter_hz: f32,
    /// Static voltage added on every leg, V (one number or six); default 0.
    pub hold_v: LegValues,
}

impl LegPidFfConfig {
    /// A configuration with the feedback of `pid`, the default actuator's back-EMF gain, raw
    /// differences and no hold term.
    pub fn from_pid(pid: &PidConfig) -> Self {
        LegPidFfConfig {
            pid: *pid,
            back_emf_v_s_per_m: ActuatorModel::default().back_emf_v_s_per_m(),
            rate_filter_hz: 0.0,
            hold_v: LegValues([0.0; LEG_COUNT]),
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.pid.validate()?;
        if !(self.back_emf_v_s_per_m.is_finite() && self.back_emf_v_s_per_m >= 0.0) {
            return Err(ConfigError::new(
                "back_emf_v_s_per_m",
                "must be a finite gain >= 0 V·s/m (K_b·2πn/p)",
            ));
        }
        if !ReferenceRate::cutoff_is_valid(self.pid.period_s, self.rate_filter_hz) {
            return Err(ConfigError::new(
                "rate_filter_hz",
                "must be >= 0 Hz (0 = raw differences) and at most 0.5/(2π·period_s)",
            ));
        }
        for (leg, value) in self.hold_v.0.iter().enumerate() {
            if !value.is_finite() {
                return Err(ConfigError::at("hold_v", leg, "must be a finite voltage"));
            }
        }
        Ok(())
    }
}

/// Wire layout (kind 3, 63 bytes): the 31 bytes of `pid` (kind 1), then `back_emf_v_s_per_m`,
/// `rate_filter_hz` and `hold_v[6]` as f32 LE.
impl ConfigCodec for LegPidFfConfig {
    fn encode(&self, writer: &mut ConfigWriter<'_>) -> Result<(), CodecError> {
        self.pid.encode(writer)?;
        writer.f32(self.back_emf_v_s_per_m)?;
        writer.f32(self.rate_filter_hz)?;
        writer.f32x6(&self.hold_v.0)
    }

    fn decode(reader: &mut ConfigReader<'_>) -> Result<Self, CodecError> {
        let kp = reader.f32()?;
        let ki = reader.f32()?;
        let kd = reader.f32()?;
        let pid = decode_options(reader, kp, ki, kd)?;
        let mut config = LegPidFfConfig::from_pid(&pid);
        config.back_emf_v_s_per_m = reader.f32()?;
        config.rate_filter_hz = reader.f32()?;
        config.hold_v = LegValues(reader.f32x6()?);
        Ok(config)
    }
}

/// Six PID loops on leg length plus the back-EMF and hold feed-forward.
#[derive(Debug, Clone)]
pub struct LegPidFfController {
    config: LegPidFfConfig,
    legs: [ChannelState; LEG_COUNT],
    reference_rate: ReferenceRate,
    started: bool,
    last_feedforward_v: [f32; LEG_COUNT],
}

impl LegPidFfController {
    /// The configuration this controller runs.
    pub fn config(&self) -> &LegPidFfConfig {
        &self.config
    }

    /// The feed-forward voltages of the last update (before saturation), V.
    pub fn feedforward_v(&self) -> [f32; LEG_COUNT] {
        self.last_feedforward_v
    }
}

impl ControlLaw for LegPidFfController {
    type Config = LegPidFfConfig;

    fn new(config: &LegPidFfConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(LegPidFfController {
            config: *config,
            legs: [ChannelState::default(); LEG_COUNT],
            reference_rate: ReferenceRate::new(config.pid.period_s, config.rate_filter_hz),
            started: false,
            last_feedforward_v: [0.0; LEG_COUNT],
        })
    }
}

impl Controller for LegPidFfController {
    fn update(&mut self, input: &ControlInput) -> [f32; LEG_COUNT] {
        let (rate_m_s, _) = self.reference_rate.update(&input.reference_leg_m);
        let mut voltages_v = [0.0; LEG_COUNT];
        for leg in 0..LEG_COUNT {
            let feedforward_v =
                self.config.back_emf_v_s_per_m * rate_m_s[leg] + self.config.hold_v.0[leg];
            self.last_feedforward_v[leg] = feedforward_v;
            voltages_v[leg] = PidController::update_channel(
                &self.config.pid,
                &mut self.legs[leg],
                self.started,
                input.measured_leg_m[leg],
                input.reference_leg_m[leg],
                feedforward_v,
            );
        }
        self.started = true;
        voltages_v
    }

    fn reset(&mut self) {
        self.legs = [ChannelState::default(); LEG_COUNT];
        self.reference_rate.reset();
        self.started = false;
        self.last_feedforward_v = [0.0; LEG_COUNT];
    }
}
