//! Parameter set of the plant: geometry, masses, motor, screw, drive, stroke, gravity.
//!
//! [`Params::default`] is the documented default set (home `z = 0.25 m`, the paper's initial pose).
//! Parameters load from YAML ([`Params::from_yaml_str`]), can be overridden one leaf at a time by a
//! dotted path ([`Params::set_path`]) and are checked by [`Params::validate`].

use serde::{Deserialize, Serialize};

use crate::kinematics::{inverse_kinematics, jacobian, Geometry};
use crate::linalg::lu_solve6;

impl Geometry {
    /// The joint layout described in [`GeometryParams`].
    pub fn from_params(params: &Params) -> Geometry {
        let g = &params.geometry;
        let mut base_joints_m = [[0.0; 3]; 6];
        let mut platform_joints_m = [[0.0; 3]; 6];
        for leg in 0..6 {
            let pair_center_deg = 120.0 * (leg / 2) as f64;
            let (base_deg, platform_deg) = if leg % 2 == 0 {
                (
                    pair_center_deg - g.base_pair_separation_deg / 2.0,
                    pair_center_deg - 60.0 + g.platform_pair_separation_deg / 2.0,
                )
            } else {
                (
                    pair_center_deg + g.base_pair_separation_deg / 2.0,
                    pair_center_deg + 60.0 - g.platform_pair_separation_deg / 2.0,
                )
            };
            let (sb, cb) = base_deg.to_radians().sin_cos();
            let (sp, cp) = platform_deg.to_radians().sin_cos();
            base_joints_m[leg] = [g.base_radius_m * cb, g.base_radius_m * sb, 0.0];
            platform_joints_m[leg] = [g.platform_radius_m * cp, g.platform_radius_m * sp, 0.0];
        }
        Geometry {
            base_joints_m,
            platform_joints_m,
        }
    }
}

/// Where the six joints sit on the base and on the platform.
///
/// Joints come in three pairs at 120°. Base pair `k` is centred on `120°·k`, its two joints
/// `±base_pair_separation_deg/2` apart from the centre; platform pairs are centred on
/// `60° + 120°·k`. Leg `2k` joins base joint `120°k − sep_b/2` to platform joint
/// `120°k − 60° + sep_p/2`, leg `2k+1` joins `120°k + sep_b/2` to `120°k + 60° − sep_p/2`
/// (the usual crossed 6-6 layout, mirror-symmetric about the x axis).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryParams {
    /// Radius of the base joint circle, m. Design choice: a 400 mm lab-scale base.
    pub base_radius_m: f64,
    /// Radius of the platform joint circle, m. Design choice: 240 mm platform joint circle.
    pub platform_radius_m: f64,
    /// Angle between the two joints of a base pair, degrees. Design choice (20°).
    pub base_pair_separation_deg: f64,
    /// Angle between the two joints of a platform pair, degrees. Design choice (20°).
    pub platform_pair_separation_deg: f64,
}

/// The home pose (the paper's initial pose `X = [0, 0, 0.25, 0, 0, 0]`, Section IV).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HomePose {
    /// m
    pub x_m: f64,
    /// m
    pub y_m: f64,
    /// m, height of the platform joint plane above the base joint plane. Paper: 0.25 m.
    pub z_m: f64,
    /// rad
    pub roll_rad: f64,
    /// rad
    pub pitch_rad: f64,
    /// rad
    pub yaw_rad: f64,
}

impl HomePose {
    /// The pose vector `[x, y, z, roll, pitch, yaw]`.
    pub fn as_pose(&self) -> [f64; 6] {
        [
            self.x_m,
            self.y_m,
            self.z_m,
            self.roll_rad,
            self.pitch_rad,
            self.yaw_rad,
        ]
    }
}

/// The moving platform as one rigid body; its centre of mass is the platform frame origin, which
/// lies in the plane of the platform joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatformParams {
    /// kg. Estimate: aluminium disc Ø300 mm × 10 mm (1.9 kg) plus a 2.1 kg payload.
    pub mass_kg: f64,
    /// Principal inertia about the platform x axis at the COM, kg·m². Thin disc: m·r²/4.
    pub inertia_xx_kg_m2: f64,
    /// kg·m². Thin disc: m·r²/4.
    pub inertia_yy_kg_m2: f64,
    /// kg·m². Thin disc: m·r²/2.
    pub inertia_zz_kg_m2: f64,
}

/// One leg as two rigid parts (Bingul & Karahan): the lower part (motor, gear, cylinder, screw)
/// pivots at the base joint, the upper part (piston rod, nut, top joint) slides along the leg
/// axis and ends at the platform joint. Both parts are slender: inertia only transverse to the axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegParams {
    /// kg. Estimate: RE 25 motor (130 g), gear stage, aluminium tube and ball screw.
    pub lower_mass_kg: f64,
    /// Distance of the lower part's COM from the base joint along the leg, m. Estimate.
    pub lower_com_from_base_joint_m: f64,
    /// Lower part inertia about its COM, transverse to the leg, kg·m². Rod: m·ℓ²/12, ℓ = 0.2 m.
    pub lower_transverse_inertia_kg_m2: f64,
    /// kg. Estimate: steel piston rod, ball nut and the top joint.
    pub upper_mass_kg: f64,
    /// Distance of the upper part's COM from the platform joint along the leg, m. Estimate.
    pub upper_com_from_platform_joint_m: f64,
    /// Upper part inertia about its COM, transverse to the leg, kg·m². Rod: m·ℓ²/12, ℓ = 0.18 m.
    pub upper_transverse_inertia_kg_m2: f64,
    /// Shortest joint-to-joint leg length (fully retracted), m. Design choice.
    pub stroke_min_m: f64,
    /// Longest joint-to-joint leg length (fully extended), m. Design choice: 120 mm stroke.
    pub stroke_max_m: f64,
}

/// The DC motor of each leg (eqs. 8, 11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorParams {
    /// Terminal resistance R, Ω. Maxon RE 25 118743 (12 V) datasheet.
    pub resistance_ohm: f64,
    /// Terminal inductance L, H. Maxon RE 25 118743 datasheet: 0.238 mH.
    pub inductance_h: f64,
    /// Torque constant K_t, N·m/A. Maxon RE 25 118743 datasheet: 23.4 mNm/A.
    pub torque_constant_nm_per_a: f64,
    /// Back-EMF constant K_b, V·s/rad. Maxon RE 25 118743 datasheet speed constant 407 rpm/V:
    /// K_b = 60/(2π·407). It differs from K_t by 0.26 % (datasheet rounding); the energy ledger
    /// books that difference separately.
    pub back_emf_constant_v_s_per_rad: f64,
    /// Rotor inertia J_motor, kg·m². Maxon RE 25 118743 datasheet: 10.3 g·cm².
    pub rotor_inertia_kg_m2: f64,
    /// Viscous friction b_motor, N·m·s/rad. Estimate: no-load friction torque (order 1 mNm) over
    /// the no-load speed (≈ 500 rad/s), modelled as viscous.
    pub viscous_friction_nm_s_per_rad: f64,
}

/// The ball screw of each leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScrewParams {
    /// Lead p (travel per screw revolution), m. SFU1204 ball screw: 4 mm.
    pub lead_m: f64,
    /// Screw inertia J_screw, kg·m². Steel Ø12 mm × 150 mm: m·r²/2.
    pub inertia_kg_m2: f64,
    /// Viscous friction b_screw, N·m·s/rad. Estimate (ball screw with light preload).
    pub viscous_friction_nm_s_per_rad: f64,
}

/// Gear, supply and encoder of each leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveParams {
    /// Gear ratio n (motor revolutions per screw revolution), dimensionless. Design choice: one
    /// 5:1 spur stage.
    pub gear_ratio: f64,
    /// Supply voltage, V: the plant clips commanded voltages to ±this (H-bridge). RE 25 nominal.
    pub supply_voltage_v: f64,
    /// Encoder counts per motor revolution. 500-CPT encoder read in quadrature (×4).
    /// Leg-length resolution = lead/(n·counts).
    pub encoder_counts_per_motor_rev: u32,
}

/// Per-leg deviations of the motors from [`MotorParams`]: a worn or demagnetised motor on some
/// legs. Neutral by default (every scale 1, no extra friction); legs are indexed 0..6 here and
/// numbered 1..6 in dotted paths (`leg_motors.torque_constant_scale.3` is leg 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegMotorParams {
    /// Factor on K_t **and** K_b of each leg's motor. Both are the same constant of a
    /// permanent-magnet motor (torque per ampere = back-EMF per rad/s, in SI units, both
    /// proportional to the magnet flux), so a demagnetised motor loses both together: it gives
    /// less force per ampere and less electrical braking. 1 = the datasheet motor.
    pub torque_constant_scale: [f64; 6],
    /// Viscous friction added to each leg's motor shaft (on top of
    /// `motor.viscous_friction_nm_s_per_rad`), N·m·s/rad. 0 = nominal.
    pub extra_viscous_friction_nm_s_per_rad: [f64; 6],
}

impl Default for LegMotorParams {
    fn default() -> Self {
        LegMotorParams {
            torque_constant_scale: [1.0; 6],
            extra_viscous_friction_nm_s_per_rad: [0.0; 6],
        }
    }
}

/// The complete parameter set. `Default` is the documented default set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Joint layout.
    pub geometry: GeometryParams,
    /// Home pose.
    pub home: HomePose,
    /// Moving platform.
    pub platform: PlatformParams,
    /// Two-part legs and their stroke.
    pub leg: LegParams,
    /// DC motor.
    pub motor: MotorParams,
    /// Ball screw.
    pub screw: ScrewParams,
    /// Gear, supply, encoder.
    pub drive: DriveParams,
    /// Per-leg motor deviations (faults); may be left out of a YAML file (neutral).
    #[serde(default)]
    pub leg_motors: LegMotorParams,
    /// Gravitational acceleration, m/s², acting along −z of the base frame. Standard gravity.
    pub gravity_m_s2: f64,
}

impl Default for Params {
    /// The default set; `model/params/default.yaml` is the same set with the sources as comments.
    fn default() -> Self {
        Params {
            geometry: GeometryParams {
                base_radius_m: 0.20,
                platform_radius_m: 0.12,
                base_pair_separation_deg: 20.0,
                platform_pair_separation_deg: 20.0,
            },
            home: HomePose {
                x_m: 0.0,
                y_m: 0.0,
                z_m: 0.25,
                roll_rad: 0.0,
                pitch_rad: 0.0,
                yaw_rad: 0.0,
            },
            platform: PlatformParams {
                mass_kg: 4.0,
                // Disc of radius 0.15 m: m·r²/4 and m·r²/2.
                inertia_xx_kg_m2: 0.0225,
                inertia_yy_kg_m2: 0.0225,
                inertia_zz_kg_m2: 0.045,
            },
            leg: LegParams {
                lower_mass_kg: 0.6,
                lower_com_from_base_joint_m: 0.08,
                // 0.6 kg · (0.2 m)² / 12.
                lower_transverse_inertia_kg_m2: 0.002,
                upper_mass_kg: 0.25,
                upper_com_from_platform_joint_m: 0.09,
                // 0.25 kg · (0.18 m)² / 12.
                upper_transverse_inertia_kg_m2: 0.000675,
                stroke_min_m: 0.23,
                stroke_max_m: 0.35,
            },
            motor: MotorParams {
                resistance_ohm: 2.18,
                inductance_h: 0.238e-3,
                torque_constant_nm_per_a: 23.4e-3,
                back_emf_constant_v_s_per_rad: 60.0 / (2.0 * std::f64::consts::PI * 407.0),
                rotor_inertia_kg_m2: 10.3e-7,
                viscous_friction_nm_s_per_rad: 1.0e-6,
            },
            screw: ScrewParams {
                lead_m: 0.004,
                // Steel (7850 kg/m³) Ø12 mm × 150 mm: m = 0.133 kg, m·r²/2 = 2.4e-6 kg·m².
                inertia_kg_m2: 2.4e-6,
                viscous_friction_nm_s_per_rad: 1.0e-5,
            },
            drive: DriveParams {
                gear_ratio: 5.0,
                supply_voltage_v: 12.0,
                encoder_counts_per_motor_rev: 2000,
            },
            leg_motors: LegMotorParams::default(),
            gravity_m_s2: 9.80665,
        }
    }
}

/// A parameter set that cannot be loaded, overridden or used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// The YAML text does not parse into a parameter set.
    #[error("parameter YAML, line {line}, column {column}: {message}")]
    Yaml {
        /// 1-based line.
        line: u64,
        /// 1-based column.
        column: u64,
        /// What the parser said.
        message: String,
    },
    /// The YAML text does not parse and the parser gave no position.
    #[error("parameter YAML: {message}")]
    YamlWithoutLocation {
        /// What the parser said.
        message: String,
    },
    /// `set_path` was given a path that names no parameter.
    #[error("unknown parameter `{path}`; valid keys: {}", valid_keys.join(", "))]
    UnknownPath {
        /// The path given.
        path: String,
        /// Every valid dotted path.
        valid_keys: Vec<String>,
    },
    /// `set_path` was given a value the parameter cannot take.
    #[error("parameter `{path}` expects {expected}, got {value}")]
    WrongValueType {
        /// The path given.
        path: String,
        /// What the parameter takes.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter is NaN or infinite.
    #[error("parameter `{path}` must be a finite number, got {value}")]
    NonFinite {
        /// Dotted path of the parameter.
        path: &'static str,
        /// The value.
        value: f64,
    },
    /// A parameter that must be strictly positive is not.
    #[error("parameter `{path}` must be > 0, got {value}")]
    NonPositive {
        /// Dotted path of the parameter.
        path: &'static str,
        /// The value.
        value: f64,
    },
    /// A parameter that must not be negative is.
    #[error("parameter `{path}` must be >= 0, got {value}")]
    Negative {
        /// Dotted path of the parameter.
        path: &'static str,
        /// The value.
        value: f64,
    },
    /// A per-leg motor deviation is out of range (`leg_motors.*`).
    #[error(
        "parameter `leg_motors.{field}.{}` must be {requirement}, got {value}",
        .leg + 1
    )]
    LegMotorOutOfRange {
        /// `torque_constant_scale` or `extra_viscous_friction_nm_s_per_rad`.
        field: &'static str,
        /// Leg index 0..6.
        leg: usize,
        /// `"a finite number > 0"` or `"a finite number >= 0"`.
        requirement: &'static str,
        /// The value.
        value: f64,
    },
    /// Two joints of the base or of the platform coincide.
    #[error(
        "{frame} joints {first} and {second} coincide; change geometry.{frame}_pair_separation_deg \
         (it must not be a multiple of 120°)"
    )]
    CoincidentJoints {
        /// `"base"` or `"platform"`.
        frame: &'static str,
        /// Index of one joint.
        first: usize,
        /// Index of the other joint.
        second: usize,
    },
    /// A leg's centre of mass lies beyond the retracted leg length.
    #[error("parameter `{path}` = {value_m} m must not exceed leg.stroke_min_m = {limit_m} m")]
    ComBeyondLeg {
        /// Dotted path of the parameter.
        path: &'static str,
        /// The value.
        value_m: f64,
        /// The retracted leg length.
        limit_m: f64,
    },
    /// The stroke is empty or reversed.
    #[error("leg.stroke_min_m = {min_m} m must be below leg.stroke_max_m = {max_m} m")]
    StrokeOrder {
        /// Minimum length.
        min_m: f64,
        /// Maximum length.
        max_m: f64,
    },
    /// A leg is too short to reach the home pose.
    #[error(
        "leg {} cannot reach the home pose: it needs {home_length_m:.6} m but \
         leg.stroke_max_m = {max_m} m; raise the stroke or lower home.z_m",
        .leg + 1
    )]
    LegCannotReachHome {
        /// Leg index 0..6.
        leg: usize,
        /// Leg length at the home pose.
        home_length_m: f64,
        /// Maximum length.
        max_m: f64,
    },
    /// A leg cannot retract enough for the home pose.
    #[error(
        "leg {} cannot retract to the home pose: it needs {home_length_m:.6} m but \
         leg.stroke_min_m = {min_m} m; lower the stroke minimum or raise home.z_m",
        .leg + 1
    )]
    HomeBelowStrokeMin {
        /// Leg index 0..6.
        leg: usize,
        /// Leg length at the home pose.
        home_length_m: f64,
        /// Minimum length.
        min_m: f64,
    },
    /// The Jacobian is singular at the home pose (the legs cannot hold it).
    #[error("the Jacobian is singular at the home pose; change the joint layout or the home pose")]
    SingularHome,
}

impl Params {
    /// Parse a parameter set from YAML. Every field is required; unknown fields are errors.
    /// Errors carry the line and column of the offending text. The result is not validated:
    /// call [`Params::validate`].
    pub fn from_yaml_str(text: &str) -> Result<Params, ParamError> {
        serde_saphyr::from_str::<Params>(text).map_err(|e| {
            // Without the parser's snippet: the file may be anything (e.g. /etc/passwd), and
            // only what parsed as YAML is worth quoting. The position is in the fields.
            let rendered = e.without_snippet().to_string();
            let message = match rendered.rfind(" at line ") {
                Some(i) => rendered[..i].to_string(),
                None => rendered,
            };
            match e.location() {
                Some(loc) => ParamError::Yaml {
                    line: loc.line(),
                    column: loc.column(),
                    message,
                },
                None => ParamError::YamlWithoutLocation { message },
            }
        })
    }

    /// The parameter set as YAML (round-trips through [`Params::from_yaml_str`]).
    pub fn to_yaml_string(&self) -> String {
        serde_saphyr::to_string(self).expect("a Params of plain numbers always serialises")
    }

    /// Every valid dotted path of [`Params::set_path`], e.g. `motor.resistance_ohm` or
    /// `leg_motors.torque_constant_scale.3` (array elements numbered from 1).
    pub fn keys() -> Vec<String> {
        let mut keys = Vec::new();
        collect_leaf_paths(&Params::default().to_json(), String::new(), &mut keys);
        keys
    }

    /// Override one parameter by its dotted path, e.g. `set_path("motor.resistance_ohm", 2.5)`.
    /// The result is not validated: call [`Params::validate`] after the last override.
    pub fn set_path(&mut self, path: &str, value: f64) -> Result<(), ParamError> {
        let unknown = || ParamError::UnknownPath {
            path: path.to_string(),
            valid_keys: Params::keys(),
        };
        let mut root = self.to_json();
        let mut node = &mut root;
        for part in path.split('.') {
            node = match node {
                // Array elements are numbered 1..=len, like the legs.
                serde_json::Value::Array(items) => part
                    .parse::<usize>()
                    .ok()
                    .and_then(|n| n.checked_sub(1))
                    .and_then(|i| items.get_mut(i)),
                _ => node.get_mut(part),
            }
            .ok_or_else(unknown)?;
        }
        let serde_json::Value::Number(old) = node else {
            return Err(unknown());
        };
        let new = if old.is_f64() {
            serde_json::Number::from_f64(value).ok_or(ParamError::WrongValueType {
                path: path.to_string(),
                expected: "a finite number",
                value,
            })?
        } else {
            let integral = value.fract() == 0.0 && value >= 0.0 && value <= f64::from(u32::MAX);
            if !integral {
                return Err(ParamError::WrongValueType {
                    path: path.to_string(),
                    expected: "a non-negative integer",
                    value,
                });
            }
            serde_json::Number::from(value as u64)
        };
        *node = serde_json::Value::Number(new);
        *self = serde_json::from_value(root).map_err(|_| ParamError::WrongValueType {
            path: path.to_string(),
            expected: "a value of the parameter's type",
            value,
        })?;
        Ok(())
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a Params of plain numbers always serialises")
    }

    /// Check the set: positive masses, inductance, resistance, constants; non-negative frictions
    /// and transverse inertias; per-leg torque-constant scales > 0 and extra frictions ≥ 0; joints
    /// distinct; `stroke_min ≤ home length ≤ stroke_max` for every leg; a non-singular Jacobian
    /// at home.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive: [(&'static str, f64); 20] = [
            ("geometry.base_radius_m", self.geometry.base_radius_m),
            (
                "geometry.platform_radius_m",
                self.geometry.platform_radius_m,
            ),
            ("home.z_m", self.home.z_m),
            ("platform.mass_kg", self.platform.mass_kg),
            ("platform.inertia_xx_kg_m2", self.platform.inertia_xx_kg_m2),
            ("platform.inertia_yy_kg_m2", self.platform.inertia_yy_kg_m2),
            ("platform.inertia_zz_kg_m2", self.platform.inertia_zz_kg_m2),
            ("leg.lower_mass_kg", self.leg.lower_mass_kg),
            ("leg.upper_mass_kg", self.leg.upper_mass_kg),
            ("leg.stroke_min_m", self.leg.stroke_min_m),
            ("leg.stroke_max_m", self.leg.stroke_max_m),
            ("motor.resistance_ohm", self.motor.resistance_ohm),
            ("motor.inductance_h", self.motor.inductance_h),
            (
                "motor.torque_constant_nm_per_a",
                self.motor.torque_constant_nm_per_a,
            ),
            (
                "motor.back_emf_constant_v_s_per_rad",
                self.motor.back_emf_constant_v_s_per_rad,
            ),
            ("motor.rotor_inertia_kg_m2", self.motor.rotor_inertia_kg_m2),
            ("screw.lead_m", self.screw.lead_m),
            ("drive.gear_ratio", self.drive.gear_ratio),
            ("drive.supply_voltage_v", self.drive.supply_voltage_v),
            (
                "drive.encoder_counts_per_motor_rev",
                f64::from(self.drive.encoder_counts_per_motor_rev),
            ),
        ];
        let non_negative: [(&'static str, f64); 8] = [
            (
                "leg.lower_com_from_base_joint_m",
                self.leg.lower_com_from_base_joint_m,
            ),
            (
                "leg.lower_transverse_inertia_kg_m2",
                self.leg.lower_transverse_inertia_kg_m2,
            ),
            (
                "leg.upper_com_from_platform_joint_m",
                self.leg.upper_com_from_platform_joint_m,
            ),
            (
                "leg.upper_transverse_inertia_kg_m2",
                self.leg.upper_transverse_inertia_kg_m2,
            ),
            (
                "motor.viscous_friction_nm_s_per_rad",
                self.motor.viscous_friction_nm_s_per_rad,
            ),
            ("screw.inertia_kg_m2", self.screw.inertia_kg_m2),
            (
                "screw.viscous_friction_nm_s_per_rad",
                self.screw.viscous_friction_nm_s_per_rad,
            ),
            ("gravity_m_s2", self.gravity_m_s2),
        ];
        let free: [(&'static str, f64); 7] = [
            (
                "geometry.base_pair_separation_deg",
                self.geometry.base_pair_separation_deg,
            ),
            (
                "geometry.platform_pair_separation_deg",
                self.geometry.platform_pair_separation_deg,
            ),
            ("home.x_m", self.home.x_m),
            ("home.y_m", self.home.y_m),
            ("home.roll_rad", self.home.roll_rad),
            ("home.pitch_rad", self.home.pitch_rad),
            ("home.yaw_rad", self.home.yaw_rad),
        ];
        for (path, value) in positive.iter().chain(&non_negative).chain(&free) {
            if !value.is_finite() {
                return Err(ParamError::NonFinite {
                    path,
                    value: *value,
                });
            }
        }
        for (path, value) in positive {
            if value <= 0.0 {
                return Err(ParamError::NonPositive { path, value });
            }
        }
        for (path, value) in non_negative {
            if value < 0.0 {
                return Err(ParamError::Negative { path, value });
            }
        }
        for (leg, (&scale, &friction)) in self
            .leg_motors
            .torque_constant_scale
            .iter()
            .zip(&self.leg_motors.extra_viscous_friction_nm_s_per_rad)
            .enumerate()
        {
            if !(scale.is_finite() && scale > 0.0) {
                return Err(ParamError::LegMotorOutOfRange {
                    field: "torque_constant_scale",
                    leg,
                    requirement: "a finite number > 0",
                    value: scale,
                });
            }
            if !(friction.is_finite() && friction >= 0.0) {
                return Err(ParamError::LegMotorOutOfRange {
                    field: "extra_viscous_friction_nm_s_per_rad",
                    leg,
                    requirement: "a finite number >= 0",
                    value: friction,
                });
            }
        }
        let leg = &self.leg;
        if leg.stroke_min_m >= leg.stroke_max_m {
            return Err(ParamError::StrokeOrder {
                min_m: leg.stroke_min_m,
                max_m: leg.stroke_max_m,
            });
        }
        for (path, value_m) in [
            (
                "leg.lower_com_from_base_joint_m",
                leg.lower_com_from_base_joint_m,
            ),
            (
                "leg.upper_com_from_platform_joint_m",
                leg.upper_com_from_platform_joint_m,
            ),
        ] {
            if value_m > leg.stroke_min_m {
                return Err(ParamError::ComBeyondLeg {
                    path,
                    value_m,
                    limit_m: leg.stroke_min_m,
                });
            }
        }
        let geometry = Geometry::from_params(self);
        for (frame, joints) in [
            ("base", &geometry.base_joints_m),
            ("platform", &geometry.platform_joints_m),
        ] {
            let radius = if frame == "base" {
                self.geometry.base_radius_m
            } else {
                self.geometry.platform_radius_m
            };
            for first in 0..6 {
                for second in (first + 1)..6 {
                    let d =
                        crate::linalg::norm3(crate::linalg::sub3(joints[first], joints[second]));
                    if d < 1e-6 * radius {
                        return Err(ParamError::CoincidentJoints {
                            frame,
                            first,
                            second,
                        });
                    }
                }
            }
        }
        let home = self.home.as_pose();
        let legs = inverse_kinematics(&geometry, &home);
        for (index, &home_length_m) in legs.length_m.iter().enumerate() {
            if home_length_m > leg.stroke_max_m {
                return Err(ParamError::LegCannotReachHome {
                    leg: index,
                    home_length_m,
                    max_m: leg.stroke_max_m,
                });
            }
            if home_length_m < leg.stroke_min_m {
                return Err(ParamError::HomeBelowStrokeMin {
                    leg: index,
                    home_length_m,
                    min_m: leg.stroke_min_m,
                });
            }
        }
        if lu_solve6(&jacobian(&geometry, &home), &[1.0; 6]).is_err() {
            return Err(ParamError::SingularHome);
        }
        Ok(())
    }
}

fn collect_leaf_paths(value: &serde_json::Value, prefix: String, out: &mut Vec<String>) {
    match value {
        serde_json::Value::Object(map) => {
            for (key, child) in map {
                let path = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                collect_leaf_paths(child, path, out);
            }
        }
        serde_json::Value::Array(items) => {
            for (index, child) in items.iter().enumerate() {
                collect_leaf_paths(child, format!("{prefix}.{}", index + 1), out);
            }
        }
        _ => out.push(prefix),
    }
}
