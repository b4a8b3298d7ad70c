//! The scenario file as written in YAML (serde types). Every struct denies unknown keys, so a
//! typo is an error that lists the valid keys. Semantic checks live in `scenario::resolve`.

use crate::reference::{Axis, Interpolation};
use serde::Deserialize;
use serde_saphyr::Spanned;
use std::collections::BTreeMap;

/// Top level of a scenario file. See `scenarios/README.md` for every key with examples.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Output name (`<out>/<name>.mcap`); defaults to the file stem.
    pub name: Option<Spanned<String>>,
    #[serde(default)]
    pub description: String,
    /// Whether the scenario is meant to pass its bounds or to fail them.
    #[serde(default)]
    pub expect: Expectation,
    /// The task this scenario runs for the report's cross-law comparison
    /// (`report::law_comparison`): scenarios of a batch with the same `compare:` share one table.
    pub compare: Option<Spanned<String>>,
    /// Simulated time, seconds.
    pub duration_s: Spanned<f64>,
    #[serde(default)]
    pub model: ModelSpec,
    #[serde(default)]
    pub initial: InitialSpec,
    /// Control law and sampling period; kept generic here and decoded into
    /// `stewart_control::ControllerConfig` by `resolve` (so errors carry a line number).
    pub controller: Spanned<serde_json::Value>,
    #[serde(default)]
    pub reference: ReferenceSpec,
    #[serde(default)]
    /// Pass/fail criteria, each of one kind of one family (`crate::bounds`).
    pub bounds: Vec<Spanned<crate::bounds::BoundSpec>>,
    /// Seed of every random fault (same seed → same run); default 0.
    pub seed: Option<Spanned<u64>>,
    /// Fault injection (`crate::fault`).
    #[serde(default)]
    pub faults: crate::fault::schema::FaultsSpec,
    /// Variants of this scenario (`crate::sweep`); expanded before the scenario is resolved.
    pub sweep: Option<Spanned<crate::sweep_schema::SweepSpec>>,
    /// `enforce` (default): refuse a reference the hardware cannot follow; `warn`: run anyway.
    #[serde(default)]
    pub reference_checks: crate::reference_check::ReferenceCheckMode,
    /// How the plant and the controller share the wire (PROTOCOL.md §5, §13); default: as
    /// `--pacing` says (lockstep v1 unless it asks for the pipelined mode).
    pub link: Option<LinkSpec>,
}

/// `link:`: the protocol mode the scenario runs in on every target.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub mode: Spanned<LinkMode>,
}

/// `link.mode`: the two modes of PROTOCOL.md.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkMode {
    /// Version 1 (§5): a sample, then its command, applied during the sample's own period.
    LockstepV1,
    /// Version 2 (§13): compact frames both ways at once, each command applied one period
    /// after its sample.
    Pipelined,
}

impl LinkMode {
    /// The name as written in YAML.
    pub fn name(self) -> &'static str {
        match self {
            LinkMode::LockstepV1 => "lockstep_v1",
            LinkMode::Pipelined => "pipelined",
        }
    }
}

/// `expect: pass` (default) or `expect: fail` (an expected failure: the run counts as passed
/// when at least one bound is violated).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Expectation {
    #[default]
    Pass,
    Fail,
}

/// Plant model selection and parameter overrides.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// A parameter-set YAML file (relative to the scenario) replacing the default set.
    pub params_file: Option<Spanned<String>>,
    /// Overrides by dotted path, e.g. `motor.resistance_ohm: 2.5`.
    #[serde(default)]
    pub params: BTreeMap<String, Spanned<f64>>,
    /// `euler` (the paper's eqs. 16–20), `rk4` or `exponential`.
    pub integrator: Option<Spanned<String>>,
    /// Integrator step `h`, seconds; must divide the controller period.
    pub plant_step_s: Option<Spanned<f64>>,
    /// Dry friction with stiction in the screw–nut contacts (`stewart_model::ScrewFriction`);
    /// default none.
    pub screw_friction: Option<Spanned<ScrewFrictionSpec>>,
    /// The H-bridge driver's current limit and PWM resolution (`stewart_model::Driver`);
    /// default ideal.
    pub driver: Option<Spanned<DriverSpec>>,
    /// A dead band in the screw–nut contacts (`stewart_model::Backlash`); default none.
    pub backlash: Option<Spanned<BacklashSpec>>,
}

/// `model.backlash`: the width of each leg's screw–nut dead band.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BacklashSpec {
    /// Legs 1..=6 with this backlash; every leg without it.
    pub legs: Option<Spanned<Vec<u8>>>,
    /// Width `b` of the dead band along the leg, m.
    pub width_m: Spanned<f64>,
    /// Which side of the dead band the leg lengths are measured on; default `motor`.
    #[serde(default)]
    pub sensor: BacklashSensorSpec,
}

/// `model.backlash.sensor`: `stewart_model::BacklashSensor`.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BacklashSensorSpec {
    /// Encoders on the motors (the nut side).
    #[default]
    Motor,
    /// Linear scales on the legs (the platform side).
    Leg,
}

/// `model.driver`: a current limit and a PWM resolution on the legs' H-bridges.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverSpec {
    /// Legs 1..=6 with this driver; every leg without it.
    pub legs: Option<Spanned<Vec<u8>>>,
    /// Current limit `I_max`, A (absent: none).
    pub current_limit_a: Option<Spanned<f64>>,
    /// PWM resolution `N`, bits, 1..=16 (absent: a continuous duty).
    pub pwm_bits: Option<Spanned<f64>>,
    /// Dead time `t_d` per switching edge, s (absent: none); needs `pwm_frequency_hz`.
    pub dead_time_s: Option<Spanned<f64>>,
    /// PWM frequency `f_pwm`, Hz (only with `dead_time_s`).
    pub pwm_frequency_hz: Option<Spanned<f64>>,
}

/// `model.screw_friction`: Coulomb + Stribeck friction with stiction along the legs, N.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScrewFrictionSpec {
    /// Legs 1..=6 with this friction; every leg without it.
    pub legs: Option<Spanned<Vec<u8>>>,
    /// Kinetic level `F_c`, N.
    pub coulomb_n: Spanned<f64>,
    /// Static (breakaway) level `F_s ≥ F_c`, N.
    pub static_n: Spanned<f64>,
    /// Stribeck velocity `v_s`, m/s.
    pub stribeck_velocity_m_s: Spanned<f64>,
}

/// Initial pose and pose rate; default: the parameter set's home pose at rest.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// `[x, y, z, roll, pitch, yaw]`, metres and radians.
    pub pose: Option<Spanned<[f64; 6]>>,
    /// Euler-angle rates `[ẋ, ẏ, ż, roll̇, pitcḣ, yaẇ]`, m/s and rad/s.
    pub pose_rate: Option<Spanned<[f64; 6]>>,
}

/// The reference pose over time: one absolute source (`hold`, `waypoints` or `csv`; default:
/// hold the initial pose) plus any number of offsets added on top.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Hold this pose (default: the initial pose).
    pub hold: Option<Spanned<[f64; 6]>>,
    /// Timed poses joined by a smooth interpolation.
    pub waypoints: Option<Spanned<WaypointsSpec>>,
    /// A CSV file `t_s,x,y,z,roll,pitch,yaw` (header line required), path relative to the
    /// scenario; interpolated linearly, held after the last row.
    pub csv: Option<Spanned<String>>,
    /// Offsets added to the absolute source, per axis.
    #[serde(default)]
    pub add: Vec<Spanned<OffsetSpec>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsSpec {
    #[serde(default)]
    pub interpolation: Interpolation,
    pub points: Vec<WaypointSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSpec {
    pub t_s: f64,
    pub pose: [f64; 6],
}

/// One offset on the reference; `amplitude`/`rate` are in m (m/s) for x, y, z and rad (rad/s)
/// for roll, pitch, yaw.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum OffsetSpec {
    /// Jump by `amplitude` at `at_s`.
    Step {
        axis: Axis,
        amplitude: f64,
        #[serde(default)]
        at_s: f64,
    },
    /// Change at `rate` per second between `start_s` and `end_s`, then hold.
    Ramp {
        axis: Axis,
        rate: f64,
        #[serde(default)]
        start_s: f64,
        end_s: f64,
    },
    /// `amplitude · sin(2π f (t − start_s) + phase_rad)` from `start_s` on (0 before).
    Sine {
        axis: Axis,
        amplitude: f64,
        frequency_hz: f64,
        #[serde(default)]
        phase_rad: f64,
        #[serde(default)]
        start_s: f64,
    },
    /// A circle of `radius_m` in the x–y plane that starts and ends at the base pose:
    /// `x = r (cos θ − 1)`, `y = r sin θ`, `θ = 2π f (t − start_s)`.
    Circle {
        radius_m: f64,
        frequency_hz: f64,
        #[serde(default)]
        start_s: f64,
    },
}
