//! Pose-space PID (`kind: pose_pid`): six PID loops on the pose error, mapped to the legs through
//! the Jacobian.
//!
//! Each sample:
//! 1. measured pose `X`: the plant's `PlantPose` when the pose stream is on
//!    ([`ControlInput::measured_pose`]), otherwise forward kinematics of the measured leg lengths
//!    on the controller ([`crate::kinematics::ForwardKinematics`], warm-started);
//! 2. reference pose `X_ref`: forward kinematics of the reference leg lengths (warm-started too);
//! 3. per axis a the PID of [`crate::pid`] on `e_a = X_ref,a − X_a` with the axis' gains, giving
//!    `u_a`; integral, anti-windup and saturation act per axis, with the axis limit
//!    `output_limit_v / max_i |J_ia|` (the command at which that axis alone saturates the leg it
//!    moves most: the rotational columns of J are lever arms of about 0.1 m, so a roll command
//!    of 12 V would move a leg by only about 1 V);
//! 4. leg voltages `V = J(X)·u` (eq. 5: `J·e_pose` is the leg-length change that removes the pose
//!    error), saturated to `±output_limit_v`.
//!
//! Units: `J`'s translational columns are dimensionless and its rotational columns are metres per
//! radian, so every gain is in volts per metre of leg motion ("leg-equivalent"): with the same
//! gains on all axes, `V ≈ K·J·e_pose ≈ K·e_leg` and the law behaves like `pid` with those gains
//! for small errors. Separate gains per axis tune heave, tilt and yaw independently; the
//! orientation error is the difference of Euler angles (valid for small errors).
//!
//! **Failure.** When forward kinematics does not converge ([`FkError`]), the controller repeats
//! its last output (0 V before the first success), leaves its loop states untouched and counts
//! the failure ([`PosePidController::fk_failures`]).

use crate::codec::{CodecError, ConfigCodec, ConfigReader, ConfigWriter};
use crate::kinematics::{legs_and_jacobian, mat6_vec, FkError, ForwardKinematics, Geometry};
use crate::open_loop::LegValues;
use crate::pid::{decode_options, encode_options, ChannelState, PidConfig, PidController};
use crate::{ConfigError, ControlInput, ControlLaw, Controller, LEG_COUNT};

/// Encoded size of [`PosePidConfig`] in a handshake, bytes (PROTOCOL.md §6.4).
pub const ENCODED_BYTES: usize = 3 * 6 * 4 + 19 + crate::kinematics::GEOMETRY_BYTES;

/// The keys of `kind: pose_pid` in YAML: [`crate::pid::PID_KEYS`], then `geometry`.
pub const KEYS: [&str; 10] = crate::pid::pid_keys_then(["geometry"]);

/// Configuration of [`PosePidController`]: a PID block whose gains are one number for all axes
/// or six (`x, y, z, roll, pitch, yaw`), each in V per metre of leg-equivalent motion (see the
/// module documentation), plus the geometry. In YAML the PID's keys sit next to `geometry`
/// ([`KEYS`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct PosePidConfig {
    /// Per-axis gains and the options shared by the six axes. Anti-windup acts per axis, on the
    /// axis command `u_a`; `output_limit_v` bounds each leg voltage (and, scaled by the
    /// Jacobian, each axis command).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub pid: PidConfig<LegValues>,
    /// Joint coordinates for forward kinematics and the Jacobian; default the layout of
    /// `stewart-model`'s default parameter set.
    pub geometry: Geometry,
}

impl PosePidConfig {
    /// Same gains on every axis, default options and geometry.
    pub fn new(kp: f32, ki: f32, kd: f32, period_s: f32) -> Self {
        PosePidConfig {
            pid: PidConfig::with_gains(
                LegValues([kp; 6]),
                LegValues([ki; 6]),
                LegValues([kd; 6]),
                period_s,
            ),
            geometry: Geometry::default(),
        }
    }

    /// The PID of one axis (0 = x … 5 = yaw).
    pub fn axis(&self, axis: usize) -> PidConfig {
        self.pid.map_gains(|gains| gains.0[axis])
    }

    /// Checks every field; the error names the first bad one (with the axis for gains).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for axis in 0..6 {
            self.axis(axis)
                .validate()
                .map_err(|e| ConfigError::at(e.field, axis, e.requirement))?;
        }
        self.geometry.validate()
    }
}

/// Wire layout (kind 4, 235 bytes): `kp[6], ki[6], kd[6]` f32 (axes x, y, z, roll, pitch, yaw),
/// bytes 12–30 of the `pid` layout (`period_s, output_limit_v, derivative_filter_tau_s` f32,
/// `form, derivative, anti_windup` u8, `back_calculation_gain` f32), then the geometry:
/// `base_joints_m[6][3]`, `platform_joints_m[6][3]` f32.
impl ConfigCodec for PosePidConfig {
    fn encode(&self, writer: &mut ConfigWriter<'_>) -> Result<(), CodecError> {
        writer.f32x6(&self.pid.kp.0)?;
        writer.f32x6(&self.pid.ki.0)?;
        writer.f32x6(&self.pid.kd.0)?;
        encode_options(&self.pid, writer)?;
        self.geometry.encode(writer)
    }

    fn decode(reader: &mut ConfigReader<'_>) -> Result<Self, CodecError> {
        let kp = LegValues(reader.f32x6()?);
        let ki = LegValues(reader.f32x6()?);
        let kd = LegValues(reader.f32x6()?);
        let pid = decode_options(reader, kp, ki, kd)?;
        let geometry = Geometry::decode(reader)?;
        Ok(PosePidConfig { pid, geometry })
    }
}

/// Six PID loops in pose space on a pose from forward kinematics.
#[derive(Debug, Clone)]
pub struct PosePidController {
    config: PosePidConfig,
    axes: [PidConfig; 6],
    states: [ChannelState; 6],
    measured_fk: ForwardKinematics,
    reference_fk: ForwardKinematics,
    started: bool,
    last_output_v: [f32; LEG_COUNT],
    fk_failures: u32,
    last_fk_error: Option<FkError>,
}

impl PosePidController {
    /// The configuration this controller runs.
    pub fn config(&self) -> &PosePidConfig {
        &self.config
    }

    /// Samples on which forward kinematics failed (the output was held).
    pub fn fk_failures(&self) -> u32 {
        self.fk_failures
    }

    /// The most recent forward-kinematics failure.
    pub fn last_fk_error(&self) -> Option<FkError> {
        self.last_fk_error
    }

    /// The pose of the last successful forward kinematics of the measured legs.
    pub fn measured_pose(&self) -> Option<[f32; 6]> {
        self.measured_fk.last_pose()
    }

    fn fail(&mut self, error: FkError) -> [f32; LEG_COUNT] {
        self.fk_failures = self.fk_failures.saturating_add(1);
        self.last_fk_error = Some(error);
        self.last_output_v
    }
}

impl ControlLaw for PosePidController {
    type Config = PosePidConfig;

    fn new(config: &PosePidConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(PosePidController {
            config: *config,
            axes: core::array::from_fn(|axis| config.axis(axis)),
            states: [ChannelState::default(); 6],
            measured_fk: ForwardKinematics::new(),
            reference_fk: ForwardKinematics::new(),
            started: false,
            last_output_v: [0.0; LEG_COUNT],
            fk_failures: 0,
            last_fk_error: None,
        })
    }
}

impl Controller for PosePidController {
    fn update(&mut self, input: &ControlInput) -> [f32; LEG_COUNT] {
        let geometry = self.config.geometry;
        let (measured_pose, jacobian) = match input.measured_pose {
            Some(pose) => (pose, legs_and_jacobian(&geometry, &pose).1),
            None => match self.measured_fk.solve(&geometry, &input.measured_leg_m) {
                Ok(solution) => (solution.pose, solution.jacobian),
                Err(error) => return self.fail(error),
            },
        };
        let reference_pose = match self.reference_fk.solve(&geometry, &input.reference_leg_m) {
            Ok(solution) => solution.pose,
            Err(error) => return self.fail(error),
        };
        let mut axis_command_v = [0.0f32; 6];
        for axis in 0..6 {
            // The command of one axis alone may just saturate the leg it moves most.
            let largest = jacobian
                .iter()
                .fold(0.0f32, |acc, row| acc.max(row[axis].abs()));
            self.axes[axis].output_limit_v = self.config.pid.output_limit_v / largest.max(1e-3);
            axis_command_v[axis] = PidController::update_channel(
                &self.axes[axis],
                &mut self.states[axis],
                self.started,
                measured_pose[axis],
                reference_pose[axis],
                0.0,
            );
        }
        self.started = true;
        let limit_v = self.config.pid.output_limit_v;
        let voltages_v = mat6_vec(&jacobian, &axis_command_v).map(|v| v.clamp(-limit_v, limit_v));
        self.last_output_v = voltages_v;
        voltages_v
    }

    fn reset(&mut self) {
        self.states = [ChannelState::default(); 6];
        self.measured_fk = ForwardKinematics::new();
        self.reference_fk = ForwardKinematics::new();
        self.started = false;
        self.last_output_v = [0.0; LEG_COUNT];
        self.fk_failures = 0;
        self.last_fk_error = None;
    }
}
