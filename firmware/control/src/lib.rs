//! `no_std` control laws shared by the simulator (`sim`), the QEMU firmware and the board firmware.
//!
//! A controller maps one [`ControlInput`] per sampling period (measured and reference leg lengths,
//! paper Section II.C) to six actuator voltages. The same code, built from the same
//! [`ControllerConfig`], runs in all three targets, so a controller that passes in `sim` is the very
//! code that is flashed. The arithmetic uses only `+ − × ÷` on `f32` (no fused multiply-add), which
//! IEEE-754 fixes bit for bit on the host and on the Cortex-M33 FPU; the pose-space laws' sine,
//! cosine and square root are built from the same operations ([`kinematics::sin_cos`],
//! [`kinematics::sqrt`]): given bit-identical inputs (see `stewart-protocol`'s quantisation), `sim`
//! and `qemu` produce bit-identical voltages.
//!
//! Control laws:
//! - [`pid`] — the paper's discrete PID per leg on leg length, Algorithm 1 or eq. (21)/(22), with
//!   output saturation, anti-windup and an optional derivative filter.
//! - [`open_loop`] — constant, step and piecewise voltage sources (paper Figs. 4–6).
//! - [`leg_pid_ff`] — the leg PID plus a back-EMF feed-forward `K_b·(2πn/p)·ṙ` and a hold term.
//! - [`pose_pid`] — forward kinematics on the controller, a PID per pose axis, `V = J·u`.
//! - [`computed_torque`] — inverse-dynamics feed-forward (point-mass platform, the actuator of
//!   eq. 12, eq. 8 for the voltage) plus the leg PID.
//!
//! Shared pieces: [`kinematics`] (f32 IK, Jacobian, Newton–Raphson FK), [`actuator`] (eqs. 8–14
//! in leg units), [`reference_rate`] (reference rate and acceleration from samples).
//!
//! ```
//! use stewart_control::{pid::PidConfig, AnyController, ControlInput, Controller, ControllerConfig};
//!
//! let config = ControllerConfig::Pid(PidConfig::new(250.0, 40.0, 1.5, 0.005));
//! let mut controller = AnyController::new(&config).expect("valid configuration");
//! let input = ControlInput {
//!     t_s: 0.0,
//!     measured_leg_m: [0.25; 6],
//!     reference_leg_m: [0.251; 6],
//!     measured_pose: None,
//! };
//! let voltages_v = controller.update(&input);
//! // Eq. (21) at k = 0: Kp·e + Ki·T·e + Kd·e/T with e = 1 mm.
//! let expected_v = 250.0 * 0.001 + 40.0 * 0.005 * 0.001 + 1.5 * 0.001 / 0.005;
//! assert!((voltages_v[0] - expected_v).abs() < 1e-5);
//! ```
//!
//! # Adding a control law
//! Everything a law needs lives in one module, plus one line in the registry:
//! 1. Write `src/my_law.rs` with a configuration type `MyLawConfig` (derive `Debug, Clone,
//!    PartialEq`, and `serde::{Serialize, Deserialize}` behind `cfg_attr(feature = "serde", ..)`; it
//!    is what the scenario YAML holds next to `kind: my_law`; a law that embeds a
//!    [`pid::PidConfig`] writes its `Deserialize` in `config_yaml.rs` instead, so that the PID's
//!    keys sit next to its own), implement [`codec::ConfigCodec`] for
//!    it (its bytes in the protocol's handshake), and a controller `MyLaw` implementing
//!    [`Controller`] and [`ControlLaw`].
//! 2. Add `pub mod my_law;` and one line `MyLaw = <kind byte>, "my_law" => my_law::MyLawConfig,
//!    MyLaw;` to the `control_laws!` invocation in this file, and the law's largest encoded size
//!    to [`MAX_CONFIG_BYTES`] (it sizes the protocol's frame buffers).
//!
//! The macro generates the variants of [`ControllerConfig`], [`ControllerKind`] and
//! [`AnyController`] (enum dispatch, no allocation) and their `match` arms, so the runner, the QEMU
//! firmware and the board firmware pick the new law up without further changes. Document the
//! configuration's byte layout in `firmware/protocol/PROTOCOL.md`.
#![no_std]
#![forbid(unsafe_code)]
// Index loops over the six legs and fixed 6 × 6 matrices read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

#[cfg(any(test, feature = "std"))]
extern crate std;

pub mod actuator;
pub mod benchmark_laws;
pub mod codec;
pub mod computed_torque;
#[cfg(feature = "serde")]
mod config_yaml;
pub mod kinematics;
pub mod leg_pid_ff;
pub mod open_loop;
pub mod pid;
pub mod pose_pid;
pub mod reference_rate;

use codec::{CodecError, ConfigCodec, ConfigReader, ConfigWriter};
use core::fmt;

/// Number of legs (and actuators) of the Stewart platform.
pub const LEG_COUNT: usize = 6;

/// What a controller sees at sampling instant k (paper Algorithm 1, line 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlInput {
    /// Simulation time of the sample, seconds.
    pub t_s: f32,
    /// Measured leg lengths `y_k` (what encoders give a real platform), metres, leg 1 first.
    pub measured_leg_m: [f32; LEG_COUNT],
    /// Reference leg lengths `r_k` (inverse kinematics of the reference pose), metres.
    pub reference_leg_m: [f32; LEG_COUNT],
    /// Measured pose `[x, y, z, roll, pitch, yaw]` (m, rad) when the plant streams it (the
    /// protocol's optional `PlantPose` message); `None` otherwise. Only `pose_pid` uses it (in
    /// place of forward kinematics of the measured legs).
    pub measured_pose: Option<[f32; 6]>,
}

/// A discrete-time controller, called once per sampling period.
pub trait Controller {
    /// Computes the six actuator voltages (V) for this sample and advances the internal state.
    fn update(&mut self, input: &ControlInput) -> [f32; LEG_COUNT];
    /// Returns to the state right after construction (paper Algorithm 1, line 1).
    fn reset(&mut self);
}

/// A control law that can be built from its configuration.
pub trait ControlLaw: Controller + Sized {
    /// The law's configuration (scenario YAML, handshake bytes).
    type Config: ConfigCodec;
    /// Builds the controller, rejecting invalid configurations.
    fn new(config: &Self::Config) -> Result<Self, ConfigError>;
}

/// An invalid configuration value: which field and what is wrong with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConfigError {
    /// Field path as written in the scenario, e.g. `period_s` or `legs[2][1].t_s`-like names.
    pub field: &'static str,
    /// Index of the offending leg or breakpoint when relevant.
    pub index: Option<u8>,
    /// What the value must satisfy.
    pub requirement: &'static str,
}

impl ConfigError {
    pub(crate) const fn new(field: &'static str, requirement: &'static str) -> Self {
        ConfigError {
            field,
            index: None,
            requirement,
        }
    }

    pub(crate) const fn at(field: &'static str, index: usize, requirement: &'static str) -> Self {
        ConfigError {
            field,
            index: Some(index as u8),
            requirement,
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index {
            Some(index) => write!(
                f,
                "`{}` (entry {}): {}",
                self.field, index, self.requirement
            ),
            None => write!(f, "`{}`: {}", self.field, self.requirement),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ConfigError {}

pub(crate) fn require_finite(value: f32, field: &'static str) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::new(field, "must be a finite number"))
    }
}

macro_rules! control_laws {
    ($( $(#[$doc:meta])* $variant:ident = $kind:literal, $name:literal
        => $module:ident :: $config:ident, $controller:ident; )+) => {
        /// Configuration of any control law; `kind` selects the law in YAML (`kind: pid`).
        #[derive(Debug, Clone, PartialEq)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[cfg_attr(feature = "serde", serde(tag = "kind"))]
        // No allocation, so no boxing: the largest variant (a full schedule) is a bounded ~0.4 kB.
        #[allow(clippy::large_enum_variant)]
        pub enum ControllerConfig {
            $( $(#[$doc])* #[cfg_attr(feature = "serde", serde(rename = $name))]
               $variant($module::$config), )+
        }

        /// The control law of a [`ControllerConfig`]; its `u8` value is the kind byte on the wire.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[repr(u8)]
        pub enum ControllerKind {
            $( $(#[$doc])* $variant = $kind, )+
        }

        /// Any control law, dispatched by `match` (no allocation, no trait objects).
        #[derive(Debug, Clone)]
        #[allow(clippy::large_enum_variant)]
        pub enum AnyController {
            $( $(#[$doc])* $variant($module::$controller), )+
        }

        impl ControllerKind {
            /// The kind of a wire byte, `None` when no law has it.
            pub fn from_wire(byte: u8) -> Option<Self> {
                match byte {
                    $( $kind => Some(ControllerKind::$variant), )+
                    _ => None,
                }
            }

            /// The name used after `kind:` in YAML.
            pub fn name(self) -> &'static str {
                match self {
                    $( ControllerKind::$variant => $name, )+
                }
            }
        }

        impl ControllerConfig {
            /// The law this configuration selects.
            pub fn kind(&self) -> ControllerKind {
                match self {
                    $( ControllerConfig::$variant(_) => ControllerKind::$variant, )+
                }
            }

            /// Writes the configuration body (without the kind byte); see PROTOCOL.md.
            pub fn encode_body(&self, writer: &mut ConfigWriter<'_>) -> Result<(), CodecError> {
                match self {
                    $( ControllerConfig::$variant(config) => config.encode(writer), )+
                }
            }

            /// Reads a configuration body of the given kind byte; all bytes must be consumed.
            pub fn decode_body(kind: u8, bytes: &[u8]) -> Result<Self, CodecError> {
                let mut reader = ConfigReader::new(bytes);
                let config = match ControllerKind::from_wire(kind) {
                    $( Some(ControllerKind::$variant) =>
                        ControllerConfig::$variant($module::$config::decode(&mut reader)?), )+
                    None => return Err(CodecError::UnknownKind(kind)),
                };
                reader.finish()?;
                Ok(config)
            }
        }

        impl AnyController {
            /// Builds the controller a configuration describes, validating it first.
            pub fn new(config: &ControllerConfig) -> Result<Self, ConfigError> {
                Ok(match config {
                    $( ControllerConfig::$variant(config) => AnyController::$variant(
                        <$module::$controller as ControlLaw>::new(config)?), )+
                })
            }

            /// The law this controller runs.
            pub fn kind(&self) -> ControllerKind {
                match self {
                    $( AnyController::$variant(_) => ControllerKind::$variant, )+
                }
            }
        }

        impl Controller for AnyController {
            fn update(&mut self, input: &ControlInput) -> [f32; LEG_COUNT] {
                match self {
                    $( AnyController::$variant(controller) => controller.update(input), )+
                }
            }

            fn reset(&mut self) {
                match self {
                    $( AnyController::$variant(controller) => controller.reset(), )+
                }
            }
        }
    };
}

control_laws! {
    /// The paper's discrete PID per leg on leg length (Algorithm 1 / eqs. 21–22).
    Pid = 1, "pid" => pid::PidConfig, PidController;
    /// Open-loop voltage sources: constant, step, piecewise schedule (paper Figs. 4–6).
    OpenLoop = 2, "open_loop" => open_loop::OpenLoopConfig, OpenLoopController;
    /// Leg PID plus back-EMF velocity feed-forward and a static hold term.
    LegPidFf = 3, "leg_pid_ff" => leg_pid_ff::LegPidFfConfig, LegPidFfController;
    /// Pose-space PID on forward kinematics, mapped to the legs by the Jacobian.
    PosePid = 4, "pose_pid" => pose_pid::PosePidConfig, PosePidController;
    /// Inverse-dynamics feed-forward (eqs. 1, 8–14, simplified) plus the leg PID.
    ComputedTorque = 5, "computed_torque" => computed_torque::ComputedTorqueConfig,
        ComputedTorqueController;
}

/// Largest encoded configuration body of the built-in laws, bytes (a full open-loop schedule).
pub const MAX_CONFIG_BYTES: usize = max_of(&[
    pid::ENCODED_BYTES,
    open_loop::MAX_ENCODED_BYTES,
    leg_pid_ff::ENCODED_BYTES,
    pose_pid::ENCODED_BYTES,
    computed_torque::ENCODED_BYTES,
]);

const fn max_of(sizes: &[usize]) -> usize {
    let mut largest = 0;
    let mut i = 0;
    while i < sizes.len() {
        if sizes[i] > largest {
            largest = sizes[i];
        }
        i += 1;
    }
    largest
}
