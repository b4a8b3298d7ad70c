//! The paper's discrete PID, one independent loop per leg on leg length (Section II.C).
//!
//! Per leg, with error `e_k = r_k − y_k` (m), period `T` (s):
//! - proportional `u_P = K_P·e_k`;
//! - integral, [`PidForm::Eq21`] (default): `u_I,k = u_I,k−1 + K_I·T·e_k` (eq. 21);
//!   [`PidForm::Algorithm1`]: `u_I,k = u_I,k−1 + K_I·T·e_k−1` (Algorithm 1, line 9);
//! - derivative `u_D = K_D·d_k`, where `d_k` is the (optionally filtered) rate of the error
//!   ([`DerivativeSource::Error`], the paper's `(e_k − e_k−1)/T`) or of the negated measurement
//!   ([`DerivativeSource::Measurement`], `−(y_k − y_k−1)/T`, no kick on reference steps);
//! - output `u_k = u_P + u_I + u_D` (eq. 22), saturated to `±output_limit_v` (the supply voltage).
//!
//! Initial state (Algorithm 1, line 1): `e_−1 = 0`, `u_I,−1 = 0`, `d_−1 = 0`; for the measurement
//! derivative `y_−1 = y_0` (so the first sample produces no derivative kick).
//!
//! **Derivative filter.** With `derivative_filter_tau_s = τ > 0` the rate passes a first-order low
//! pass `τ·ḋ + d = ė`, discretised by backward Euler (stable for every τ ≥ 0, and exactly the
//! paper's unfiltered difference at τ = 0):
//! `d_k = (τ·d_k−1 + (e_k − e_k−1)) / (τ + T)`.
//! A unit error step at k = 0 therefore gives `d_k = a^k / (τ + T)` with `a = τ / (τ + T)`.
//!
//! **Anti-windup** (see [`AntiWindup`]): what happens to the integral while the output saturates.

use crate::codec::{CodecError, ConfigCodec, ConfigReader, ConfigWriter};
use crate::{require_finite, ConfigError, ControlInput, ControlLaw, Controller, LEG_COUNT};

/// Which error the integral accumulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum PidForm {
    /// Eq. (21): `u_I,k = u_I,k−1 + K_I·T·e_k` (backward rectangle). The default.
    #[default]
    Eq21,
    /// Algorithm 1, line 9: `u_I,k = u_I,k−1 + K_I·T·e_k−1` (forward rectangle, one sample later).
    Algorithm1,
}

/// What the derivative term differentiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum DerivativeSource {
    /// The error `e = r − y`, as in the paper (kicks on reference steps). The default.
    #[default]
    Error,
    /// The negated measurement `−y` (equal to the error's rate for a constant reference).
    Measurement,
}

/// What the integral does while the output saturates at `±output_limit_v`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum AntiWindup {
    /// The integral keeps accumulating (the paper's Algorithm 1). It can wind up far beyond the
    /// supply voltage and then holds the output saturated long after the error changed sign.
    #[default]
    Off,
    /// Conditional integration: the step's integral update is skipped when the unsaturated output
    /// is beyond the limit and the update would push it further out (same sign as the excess);
    /// the output is then recomputed with the held integral and saturated.
    Clamp,
    /// Back-calculation: after saturating, the integral is corrected by
    /// `gain·T·(u_saturated − u_unsaturated)`, bleeding the excess off with rate `gain` (1/s).
    /// Choose `0 < gain ≤ 1/T`; `gain = 1/T` removes the whole excess in one step.
    BackCalculation {
        /// Tracking gain, 1/s.
        gain: f32,
    },
}

pub(crate) fn default_output_limit_v() -> f32 {
    12.0
}

/// Encoded size of [`PidConfig`] in a handshake, bytes (PROTOCOL.md §6.1).
pub const ENCODED_BYTES: usize = 6 * 4 + 3 + 4;

/// The keys of a PID block in YAML, in declaration order (every law that embeds a [`PidConfig`]
/// accepts them next to its own keys).
pub const PID_KEYS: [&str; 9] = [
    "kp",
    "ki",
    "kd",
    "period_s",
    "form",
    "anti_windup",
    "derivative",
    "derivative_filter_tau_s",
    "output_limit_v",
];

/// [`PID_KEYS`] followed by a law's own keys: the key list of a law that embeds a PID block.
/// `N` must be `PID_KEYS.len() + M` (checked when the constant is evaluated).
pub const fn pid_keys_then<const M: usize, const N: usize>(
    own: [&'static str; M],
) -> [&'static str; N] {
    assert!(N == PID_KEYS.len() + M, "N must be PID_KEYS.len() + M");
    let mut keys = [""; N];
    let mut i = 0;
    while i < PID_KEYS.len() {
        keys[i] = PID_KEYS[i];
        i += 1;
    }
    let mut j = 0;
    while j < M {
        keys[PID_KEYS.len() + j] = own[j];
        j += 1;
    }
    keys
}

/// Configuration of [`PidController`] (same gains for all six legs). The gain type `G` is `f32`
/// for one loop per leg; `pose_pid` uses one gain per pose axis (`PidConfig<LegValues>`).
///
/// In YAML the keys are [`PID_KEYS`]; `kp`, `ki`, `kd` and `period_s` are required, the others
/// default to the paper's choices (see [`PidConfig::new`]). The laws that embed a PID take the
/// same keys at their own level (see `crate::config_yaml`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct PidConfig<G = f32> {
    /// Proportional gain `K_P`, V/m.
    pub kp: G,
    /// Integral gain `K_I`, V/(m·s).
    pub ki: G,
    /// Derivative gain `K_D`, V·s/m.
    pub kd: G,
    /// Sampling period `T`, s (normally the scenario's controller period).
    pub period_s: f32,
    /// Integral form; default [`PidForm::Eq21`].
    pub form: PidForm,
    /// Anti-windup; default [`AntiWindup::Off`] (the paper).
    pub anti_windup: AntiWindup,
    /// Derivative source; default [`DerivativeSource::Error`] (the paper).
    pub derivative: DerivativeSource,
    /// Derivative low-pass time constant τ, s; 0 (default) disables the filter.
    pub derivative_filter_tau_s: f32,
    /// Output saturation `±output_limit_v`, V (the supply voltage); default 12 V.
    pub output_limit_v: f32,
}

impl<G> PidConfig<G> {
    /// The given gains and period with the paper's defaults for everything else.
    pub(crate) fn with_gains(kp: G, ki: G, kd: G, period_s: f32) -> Self {
        PidConfig {
            kp,
            ki,
            kd,
            period_s,
            form: PidForm::Eq21,
            anti_windup: AntiWindup::Off,
            derivative: DerivativeSource::Error,
            derivative_filter_tau_s: 0.0,
            output_limit_v: default_output_limit_v(),
        }
    }

    /// The same options with each gain mapped by `gain` (e.g. one pose axis of per-axis gains).
    pub fn map_gains<H>(&self, gain: impl Fn(&G) -> H) -> PidConfig<H> {
        PidConfig {
            kp: gain(&self.kp),
            ki: gain(&self.ki),
            kd: gain(&self.kd),
            period_s: self.period_s,
            form: self.form,
            anti_windup: self.anti_windup,
            derivative: self.derivative,
            derivative_filter_tau_s: self.derivative_filter_tau_s,
            output_limit_v: self.output_limit_v,
        }
    }
}

impl PidConfig {
    /// A PID with the paper's defaults (eq. 21, no anti-windup, derivative on error, no filter,
    /// 12 V supply).
    pub fn new(kp: f32, ki: f32, kd: f32, period_s: f32) -> Self {
        PidConfig::with_gains(kp, ki, kd, period_s)
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_finite(self.kp, "kp")?;
        require_finite(self.ki, "ki")?;
        require_finite(self.kd, "kd")?;
        if !(self.period_s.is_finite() && self.period_s > 0.0) {
            return Err(ConfigError::new(
                "period_s",
                "must be a finite period > 0 s",
            ));
        }
        if !(self.derivative_filter_tau_s.is_finite() && self.derivative_filter_tau_s >= 0.0) {
            return Err(ConfigError::new(
                "derivative_filter_tau_s",
                "must be a finite time constant >= 0 s (0 disables the filter)",
            ));
        }
        if !(self.output_limit_v.is_finite() && self.output_limit_v > 0.0) {
            return Err(ConfigError::new(
                "output_limit_v",
                "must be a finite voltage > 0 V",
            ));
        }
        if let AntiWindup::BackCalculation { gain } = self.anti_windup {
            if !(gain.is_finite() && gain > 0.0 && gain * self.period_s <= 1.0) {
                return Err(ConfigError::new(
                    "anti_windup.back_calculation.gain",
                    "must satisfy 0 < gain <= 1/period_s (1/s)",
                ));
            }
        }
        Ok(())
    }
}

/// Wire layout (kind 1, 31 bytes): `kp, ki, kd, period_s, output_limit_v,
/// derivative_filter_tau_s` as f32 LE; `form` u8 (0 eq21, 1 algorithm1); `derivative` u8
/// (0 error, 1 measurement); `anti_windup` u8 (0 off, 1 clamp, 2 back_calculation);
/// `back_calculation_gain` f32 LE (0 unless back_calculation).
impl ConfigCodec for PidConfig {
    fn encode(&self, writer: &mut ConfigWriter<'_>) -> Result<(), CodecError> {
        for value in [self.kp, self.ki, self.kd] {
            writer.f32(value)?;
        }
        encode_options(self, writer)
    }

    fn decode(reader: &mut ConfigReader<'_>) -> Result<Self, CodecError> {
        let kp = reader.f32()?;
        let ki = reader.f32()?;
        let kd = reader.f32()?;
        decode_options(reader, kp, ki, kd)
    }
}

/// Bytes 12–30 of the PID layout (everything but the gains): `period_s, output_limit_v,
/// derivative_filter_tau_s` f32, `form, derivative, anti_windup` u8, `back_calculation_gain` f32.
/// Shared by the laws that embed a PID.
pub(crate) fn encode_options<G>(
    config: &PidConfig<G>,
    writer: &mut ConfigWriter<'_>,
) -> Result<(), CodecError> {
    for value in [
        config.period_s,
        config.output_limit_v,
        config.derivative_filter_tau_s,
    ] {
        writer.f32(value)?;
    }
    writer.u8(match config.form {
        PidForm::Eq21 => 0,
        PidForm::Algorithm1 => 1,
    })?;
    writer.u8(match config.derivative {
        DerivativeSource::Error => 0,
        DerivativeSource::Measurement => 1,
    })?;
    let (anti_windup, gain) = match config.anti_windup {
        AntiWindup::Off => (0, 0.0),
        AntiWindup::Clamp => (1, 0.0),
        AntiWindup::BackCalculation { gain } => (2, gain),
    };
    writer.u8(anti_windup)?;
    writer.f32(gain)
}

/// Reads what [`encode_options`] wrote and completes a [`PidConfig`] with the given gains.
pub(crate) fn decode_options<G>(
    reader: &mut ConfigReader<'_>,
    kp: G,
    ki: G,
    kd: G,
) -> Result<PidConfig<G>, CodecError> {
    let period_s = reader.f32()?;
    let output_limit_v = reader.f32()?;
    let derivative_filter_tau_s = reader.f32()?;
    let form = match reader.u8()? {
        0 => PidForm::Eq21,
        1 => PidForm::Algorithm1,
        value => {
            return Err(CodecError::BadEnum {
                field: "form",
                value,
            })
        }
    };
    let derivative = match reader.u8()? {
        0 => DerivativeSource::Error,
        1 => DerivativeSource::Measurement,
        value => {
            return Err(CodecError::BadEnum {
                field: "derivative",
                value,
            })
        }
    };
    let anti_windup_code = reader.u8()?;
    let gain = reader.f32()?;
    let anti_windup = match anti_windup_code {
        0 => AntiWindup::Off,
        1 => AntiWindup::Clamp,
        2 => AntiWindup::BackCalculation { gain },
        value => {
            return Err(CodecError::BadEnum {
                field: "anti_windup",
                value,
            })
        }
    };
    Ok(PidConfig {
        kp,
        ki,
        kd,
        period_s,
        form,
        anti_windup,
        derivative,
        derivative_filter_tau_s,
        output_limit_v,
    })
}

/// Stored variables of one loop (Algorithm 1, lines 15–16): a leg here, a pose axis in
/// `pose_pid`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct ChannelState {
    previous_error_m: f32,
    previous_measured_m: f32,
    integral_v: f32,
    /// Filtered rate `d_k−1` of the differentiated signal, m/s.
    rate_m_per_s: f32,
}

/// Six independent PID loops on leg length.
#[derive(Debug, Clone)]
pub struct PidController {
    config: PidConfig,
    legs: [ChannelState; LEG_COUNT],
    started: bool,
}

impl PidController {
    /// The configuration this controller runs.
    pub fn config(&self) -> &PidConfig {
        &self.config
    }

    /// The integral terms `u_I,k` of the last update, V (for telemetry and tests).
    pub fn integral_v(&self) -> [f32; LEG_COUNT] {
        let mut out = [0.0; LEG_COUNT];
        for (value, leg) in out.iter_mut().zip(self.legs.iter()) {
            *value = leg.integral_v;
        }
        out
    }

    /// One loop's update. `feedforward_v` is added to `u_P + u_I + u_D` before the saturation, so
    /// that anti-windup sees the whole command (0 for the plain PID).
    pub(crate) fn update_channel(
        config: &PidConfig,
        leg: &mut ChannelState,
        started: bool,
        measured_m: f32,
        reference_m: f32,
        feedforward_v: f32,
    ) -> f32 {
        let period_s = config.period_s;
        let limit_v = config.output_limit_v;
        let error_m = reference_m - measured_m;

        let proportional_v = config.kp * error_m;

        let integrated_error_m = match config.form {
            PidForm::Eq21 => error_m,
            PidForm::Algorithm1 => leg.previous_error_m,
        };
        let integral_candidate_v = leg.integral_v + config.ki * period_s * integrated_error_m;

        let change_m = match config.derivative {
            DerivativeSource::Error => error_m - leg.previous_error_m,
            DerivativeSource::Measurement if started => -(measured_m - leg.previous_measured_m),
            DerivativeSource::Measurement => 0.0,
        };
        let tau_s = config.derivative_filter_tau_s;
        let rate_m_per_s = (tau_s * leg.rate_m_per_s + change_m) / (tau_s + period_s);
        let derivative_v = config.kd * rate_m_per_s;

        let unsaturated_v = proportional_v + integral_candidate_v + derivative_v + feedforward_v;
        let mut output_v = unsaturated_v.clamp(-limit_v, limit_v);
        leg.integral_v = match config.anti_windup {
            AntiWindup::Off => integral_candidate_v,
            AntiWindup::Clamp => {
                let increment_v = integral_candidate_v - leg.integral_v;
                let pushes_further = (unsaturated_v > limit_v && increment_v > 0.0)
                    || (unsaturated_v < -limit_v && increment_v < 0.0);
                if pushes_further {
                    output_v = (proportional_v + leg.integral_v + derivative_v + feedforward_v)
                        .clamp(-limit_v, limit_v);
                    leg.integral_v
                } else {
                    integral_candidate_v
                }
            }
            AntiWindup::BackCalculation { gain } => {
                integral_candidate_v + gain * period_s * (output_v - unsaturated_v)
            }
        };

        leg.previous_error_m = error_m;
        leg.previous_measured_m = measured_m;
        leg.rate_m_per_s = rate_m_per_s;
        output_v
    }
}

impl ControlLaw for PidController {
    type Config = PidConfig;

    fn new(config: &PidConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(PidController {
            config: *config,
            legs: [ChannelState::default(); LEG_COUNT],
            started: false,
        })
    }
}

impl Controller for PidController {
    fn update(&mut self, input: &ControlInput) -> [f32; LEG_COUNT] {
        let mut voltages_v = [0.0; LEG_COUNT];
        for (leg_index, voltage_v) in voltages_v.iter_mut().enumerate() {
            *voltage_v = Self::update_channel(
                &self.config,
                &mut self.legs[leg_index],
                self.started,
                input.measured_leg_m[leg_index],
                input.reference_leg_m[leg_index],
                0.0,
            );
        }
        self.started = true;
        voltages_v
    }

    fn reset(&mut self) {
        self.legs = [ChannelState::default(); LEG_COUNT];
        self.started = false;
    }
}
