//! Computed-torque (inverse-dynamics) feed-forward plus a leg-space PID (`kind: computed_torque`).
//!
//! Each sample, from the reference leg lengths `r`:
//! 1. reference pose `X_ref` by forward kinematics on the controller (warm-started) and the
//!    Jacobian `J(X_ref)` (eq. 5);
//! 2. `ṙ, r̈` (legs) and `Ẍ_ref` (pose) from the reference samples ([`crate::reference_rate`]);
//! 3. the generalised force the platform needs, `Q = [m·ẍ, m·ÿ, m·(z̈ + g), I_xx·φ̈, I_yy·θ̈,
//!    I_zz·ψ̈]`, and the leg forces `F = J⁻ᵀ·Q` (eq. 1 solved for F with the simplified M, G);
//! 4. per leg the current `I_ff = (F + (M_a/K_a)·r̈ + (N_a/K_a)·ṙ) / (K_t/K_a)` (eq. 12) and the
//!    voltage `V_ff = R·I_ff + K_b·(2πn/p)·ṙ` (eqs. 8–9, [`crate::actuator`]);
//! 5. `V = sat(PID(r − y) + V_ff)`: the PID of [`crate::pid`] on the leg error corrects what the
//!    model leaves out (the feed-forward enters before the saturation, so anti-windup sees it).
//!
//! **Simplifications** (what keeps it at a few thousand flops for a Cortex-M33 at 1 kHz):
//! - the platform is a point mass `m` at its frame origin for translation (`payload_mass_kg`,
//!   which should include the share of the legs' weight the actuators carry) plus a diagonal
//!   inertia for rotation: `M(X)` is replaced by `diag(m, m, m, I_xx, I_yy, I_zz)`, i.e. `E ≈ 𝟙`
//!   and the body axes ≈ the base axes (small angles);
//! - no Coriolis / centrifugal terms (`V(X, Ẋ)·Ẋ = 0`) and no leg-body dynamics beyond the mass
//!   share; the actuator's reflected inertia and damping (eq. 12) are modelled exactly;
//! - `J̇·Ẋ` is not needed: `ṙ` and `r̈` come straight from the leg references;
//! - no inductance (`L·İ`, `L/R ≈ 0.1 ms`) and no supply limit inside the model (the output is
//!   saturated once, at the end).
//!
//! **Failure.** When forward kinematics fails ([`FkError`]) or `Jᵀ` is singular, the controller
//! repeats its last output, leaves its states untouched and counts the failure
//! ([`ComputedTorqueController::fk_failures`]).

use crate::actuator::ActuatorModel;
use crate::codec::{CodecError, ConfigCodec, ConfigReader, ConfigWriter};
use crate::kinematics::{solve6, transpose6, FkError, ForwardKinematics, Geometry};
use crate::pid::{decode_options, ChannelState, PidConfig, PidController};
use crate::reference_rate::ReferenceRate;
use crate::{require_finite, ConfigError, ControlInput, ControlLaw, Controller, LEG_COUNT};

/// Encoded size of [`ComputedTorqueConfig`] in a handshake, bytes (PROTOCOL.md §6.5).
pub const ENCODED_BYTES: usize =
    31 + crate::actuator::ACTUATOR_MODEL_BYTES + 4 * 6 + crate::kinematics::GEOMETRY_BYTES;

/// Default mass the legs carry, kg: the default platform (4 kg) plus the share of the six legs'
/// weight that loads the actuators at home (a test derives it from `stewart-model`'s hold force).
pub const DEFAULT_PAYLOAD_MASS_KG: f32 = 5.6;

/// Default bandwidth of the reference rate filter, Hz.
pub const DEFAULT_RATE_FILTER_HZ: f32 = 25.0;

/// Default `[I_xx, I_yy, I_zz]` of the platform, kg·m² (the default platform's).
pub const DEFAULT_PLATFORM_INERTIA_KG_M2: [f32; 3] = [0.0225, 0.0225, 0.045];

/// Default gravity, m/s² (standard gravity).
pub const DEFAULT_GRAVITY_M_S2: f32 = 9.80665;

/// The keys of `kind: computed_torque` in YAML: [`crate::pid::PID_KEYS`], then the model's.
pub const KEYS: [&str; 15] = crate::pid::pid_keys_then([
    "actuator",
    "payload_mass_kg",
    "platform_inertia_kg_m2",
    "gravity_m_s2",
    "rate_filter_hz",
    "geometry",
]);

/// Configuration of [`ComputedTorqueController`]: the PID of `kind: pid` (the correction on the
/// leg error) plus the model. In YAML the PID's keys sit next to the model's ([`KEYS`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ComputedTorqueConfig {
    /// The feedback on the leg error.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub pid: PidConfig,
    /// Motor, screw and drive constants; default `stewart-model`'s.
    pub actuator: ActuatorModel,
    /// Translating mass the legs carry, kg; default [`DEFAULT_PAYLOAD_MASS_KG`].
    pub payload_mass_kg: f32,
    /// `[I_xx, I_yy, I_zz]` of the platform about its frame axes, kg·m²; default
    /// [`DEFAULT_PLATFORM_INERTIA_KG_M2`].
    pub platform_inertia_kg_m2: [f32; 3],
    /// Gravity along −z of the base frame, m/s²; default [`DEFAULT_GRAVITY_M_S2`].
    pub gravity_m_s2: f32,
    /// Bandwidth of the reference rate and acceleration filter, Hz (0 = raw differences);
    /// default [`DEFAULT_RATE_FILTER_HZ`].
    pub rate_filter_hz: f32,
    /// Joint coordinates; default the layout of `stewart-model`'s default parameter set.
    pub geometry: Geometry,
}

impl ComputedTorqueConfig {
    /// The feedback of `pid` with the default model (`stewart-model`'s default parameter set).
    pub fn from_pid(pid: &PidConfig) -> Self {
        ComputedTorqueConfig {
            pid: *pid,
            actuator: ActuatorModel::default(),
            payload_mass_kg: DEFAULT_PAYLOAD_MASS_KG,
            platform_inertia_kg_m2: DEFAULT_PLATFORM_INERTIA_KG_M2,
            gravity_m_s2: DEFAULT_GRAVITY_M_S2,
            rate_filter_hz: DEFAULT_RATE_FILTER_HZ,
            geometry: Geometry::default(),
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.pid.validate()?;
        self.actuator.validate()?;
        if !(self.payload_mass_kg.is_finite() && self.payload_mass_kg >= 0.0) {
            return Err(ConfigError::new(
                "payload_mass_kg",
                "must be a finite mass >= 0 kg",
            ));
        }
        for (axis, value) in self.platform_inertia_kg_m2.iter().enumerate() {
            if !(value.is_finite() && *value >= 0.0) {
                return Err(ConfigError::at(
                    "platform_inertia_kg_m2",
                    axis,
                    "must be a finite inertia >= 0 kg·m²",
                ));
            }
        }
        require_finite(self.gravity_m_s2, "gravity_m_s2")?;
        if !ReferenceRate::cutoff_is_valid(self.pid.period_s, self.rate_filter_hz) {
            return Err(ConfigError::new(
                "rate_filter_hz",
                "must be >= 0 Hz (0 = raw differences) and at most 0.5/(2π·period_s)",
            ));
        }
        self.geometry.validate()
    }
}

/// Wire layout (kind 5, 235 bytes): the 31 bytes of `pid` (kind 1); the actuator's nine f32
/// (`resistance_ohm, torque_constant_nm_per_a, back_emf_constant_v_s_per_rad, gear_ratio,
/// screw_lead_m, rotor_inertia_kg_m2, screw_inertia_kg_m2, motor_viscous_friction_nm_s_per_rad,
/// screw_viscous_friction_nm_s_per_rad`); `payload_mass_kg`, `platform_inertia_kg_m2[3]`,
/// `gravity_m_s2`, `rate_filter_hz` f32; the geometry (`base_joints_m[6][3]`,
/// `platform_joints_m[6][3]` f32).
impl ConfigCodec for ComputedTorqueConfig {
    fn encode(&self, writer: &mut ConfigWriter<'_>) -> Result<(), CodecError> {
        self.pid.encode(writer)?;
        self.actuator.encode(writer)?;
        writer.f32(self.payload_mass_kg)?;
        self.platform_inertia_kg_m2
            .iter()
            .try_for_each(|v| writer.f32(*v))?;
        writer.f32(self.gravity_m_s2)?;
        writer.f32(self.rate_filter_hz)?;
        self.geometry.encode(writer)
    }

    fn decode(reader: &mut ConfigReader<'_>) -> Result<Self, CodecError> {
        let kp = reader.f32()?;
        let ki = reader.f32()?;
        let kd = reader.f32()?;
        let pid = decode_options(reader, kp, ki, kd)?;
        let mut config = ComputedTorqueConfig::from_pid(&pid);
        config.actuator = ActuatorModel::decode(reader)?;
        config.payload_mass_kg = reader.f32()?;
        for value in config.platform_inertia_kg_m2.iter_mut() {
            *value = reader.f32()?;
        }
        config.gravity_m_s2 = reader.f32()?;
        config.rate_filter_hz = reader.f32()?;
        config.geometry = Geometry::decode(reader)?;
        Ok(config)
    }
}

/// The feed-forward of one sample, for telemetry and tests.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Feedforward {
    /// Leg forces `F = J⁻ᵀ·Q`, N.
    pub force_n: [f32; LEG_COUNT],
    /// Currents `I_ff`, A.
    pub current_a: [f32; LEG_COUNT],
    /// Voltages `V_ff`, V.
    pub voltage_v: [f32; LEG_COUNT],
}

/// Inverse-dynamics feed-forward plus six PID loops on leg length.
#[derive(Debug, Clone)]
pub struct ComputedTorqueController {
    config: ComputedTorqueConfig,
    legs: [ChannelState; LEG_COUNT],
    reference_fk: ForwardKinematics,
    leg_rate: ReferenceRate,
    pose_rate: ReferenceRate,
    started: bool,
    last_output_v: [f32; LEG_COUNT],
    last_feedforward: Feedforward,
    fk_failures: u32,
    last_fk_error: Option<FkError>,
}

impl ComputedTorqueController {
    /// The configuration this controller runs.
    pub fn config(&self) -> &ComputedTorqueConfig {
        &self.config
    }

    /// The feed-forward of the last successful update.
    pub fn feedforward(&self) -> Feedforward {
        self.last_feedforward
    }

    /// Samples on which forward kinematics (or `Jᵀ`) failed and the output was held.
    pub fn fk_failures(&self) -> u32 {
        self.fk_failures
    }

    /// The most recent failure.
    pub fn last_fk_error(&self) -> Option<FkError> {
        self.last_fk_error
    }

    /// The feed-forward for the reference pose's Jacobian `jacobian`, leg rates and accelerations
    /// `rate_m_s`, `acceleration_m_s2` and pose accelerations `pose_acceleration` (steps 3–4 of
    /// the module documentation); `None` when `Jᵀ` is singular.
    pub fn inverse_dynamics(
        config: &ComputedTorqueConfig,
        jacobian: &[[f32; 6]; 6],
        rate_m_s: &[f32; LEG_COUNT],
        acceleration_m_s2: &[f32; LEG_COUNT],
        pose_acceleration: &[f32; 6],
    ) -> Option<Feedforward> {
        let m = config.payload_mass_kg;
        let inertia = &config.platform_inertia_kg_m2;
        let wrench = [
            m * pose_acceleration[0],
            m * pose_acceleration[1],
            m * (pose_acceleration[2] + config.gravity_m_s2),
            inertia[0] * pose_acceleration[3],
            inertia[1] * pose_acceleration[4],
            inertia[2] * pose_acceleration[5],
        ];
        let force_n = solve6(&transpose6(jacobian), &wrench)?;
        let mut feedforward = Feedforward {
            force_n,
            ..Feedforward::default()
        };
        for leg in 0..LEG_COUNT {
            let current_a =
                config
                    .actuator
                    .current_for_a(force_n[leg], rate_m_s[leg], acceleration_m_s2[leg]);
            feedforward.current_a[leg] = current_a;
            feedforward.voltage_v[leg] = config.actuator.voltage_for_v(current_a, rate_m_s[leg]);
        }
        Some(feedforward)
    }

    fn fail(&mut self, error: FkError) -> [f32; LEG_COUNT] {
        self.fk_failures = self.fk_failures.saturating_add(1);
        self.last_fk_error = Some(error);
        self.last_output_v
    }
}

impl ControlLaw for ComputedTorqueController {
    type Config = ComputedTorqueConfig;

    fn new(config: &ComputedTorqueConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(ComputedTorqueController {
            config: *config,
            legs: [ChannelState::default(); LEG_COUNT],
            reference_fk: ForwardKinematics::new(),
            leg_rate: ReferenceRate::new(config.pid.period_s, config.rate_filter_hz),
            pose_rate: ReferenceRate::new(config.pid.period_s, config.rate_filter_hz),
            started: false,
            last_output_v: [0.0; LEG_COUNT],
            last_feedforward: Feedforward::default(),
            fk_failures: 0,
            last_fk_error: None,
        })
    }
}

impl Controller for ComputedTorqueController {
    fn update(&mut self, input: &ControlInput) -> [f32; LEG_COUNT] {
        let solution = match self
            .reference_fk
            .solve(&self.config.geometry, &input.reference_leg_m)
        {
            Ok(solution) => solution,
            Err(error) => return self.fail(error),
        };
        let (rate_m_s, acceleration_m_s2) = self.leg_rate.update(&input.reference_leg_m);
        let (_, pose_acceleration) = self.pose_rate.update(&solution.pose);
        let Some(feedforward) = Self::inverse_dynamics(
            &self.config,
            &solution.jacobian,
            &rate_m_s,
            &acceleration_m_s2,
            &pose_acceleration,
        ) else {
            return self.fail(FkError::Singular);
        };
        let mut voltages_v = [0.0; LEG_COUNT];
        for leg in 0..LEG_COUNT {
            voltages_v[leg] = PidController::update_channel(
                &self.config.pid,
                &mut self.legs[leg],
                self.started,
                input.measured_leg_m[leg],
                input.reference_leg_m[leg],
                feedforward.voltage_v[leg],
            );
        }
        self.started = true;
        self.last_feedforward = feedforward;
        self.last_output_v = voltages_v;
        voltages_v
    }

    fn reset(&mut self) {
        self.legs = [ChannelState::default(); LEG_COUNT];
        self.reference_fk = ForwardKinematics::new();
        self.leg_rate.reset();
        self.pose_rate.reset();
        self.started = false;
        self.last_output_v = [0.0; LEG_COUNT];
        self.last_feedforward = Feedforward::default();
        self.fk_failures = 0;
        self.last_fk_error = None;
    }
}
