//! # stewart-model: the Stewart-platform plant
//!
//! A 6-DOF Stewart platform with six DC-motor ball-screw legs, after the paper
//! "Digital Twin of a Stewart Platform for Embedded Control Testing Using HIL Simulation"
//! (equation numbers below refer to it) and Bingul & Karahan's dynamic model.
//!
//! ## Conventions (used everywhere in this crate)
//! - Pose `X = [x, y, z, roll, pitch, yaw]` of the platform frame in the base frame, m and rad;
//!   the base frame has z up, gravity along −z; base joints lie in its z = 0 plane, platform
//!   joints in the platform frame's z = 0 plane, and the platform's COM is its frame origin.
//! - Rotation `R = Rz(yaw)·Ry(pitch)·Rx(roll)` (platform → base).
//! - `Ẋ` holds Euler-angle rates, not angular velocity: `ω = E(pitch, yaw)·[roll̇, pitcḣ, yaẇ]`
//!   with `E = [[cψcθ, −sψ, 0], [sψcθ, cψ, 0], [−sθ, 0, 1]]` (θ = pitch, ψ = yaw), ω in the
//!   base frame.
//! - Leg i joins base joint `b_i` to platform joint `p_i`: `L_i = R·p_i + P − b_i` (eq. 7).
//!   Legs are numbered 0..6; leg forces and currents are positive when they extend the leg.
//! - Matrices are `[[f64; 6]; 6]`, row-major.
//!
//! ## Map
//! - [`params`]: the parameter set (YAML, dotted-path overrides, validation).
//! - [`kinematics`]: IK (eq. 7), J (eq. 5), J̇ (eq. 6), FK (Newton–Raphson), stroke check.
//! - [`dynamics`]: M, V·Ẋ, G (eq. 1), actuator constants (eq. 12), eqs. 10, 14, 19.
//! - [`integrator`]: `euler` (eqs. 16–20), `rk4`, `exponential`.
//! - [`limits`]: stroke, joint-angle and leg-clearance checks of a pose; the legs' no-load
//!   speed, stall force and torque–speed line; the motor force a motion needs.
//! - [`workspace`]: the reachable heave interval at a pose.
//! - [`plant`]: [`Plant`] (zero-order hold, divergence detection, energy ledger) and
//!   [`hold_voltages`].
//!
//! A plant step allocates nothing: all state and scratch are fixed-size arrays on the stack.
//!
//! ## Example
//! ```
//! use stewart_model::{hold_voltages, Integrator, Params, Plant};
//!
//! let params = Params::default();
//! let home = params.home.as_pose();
//! let volts = hold_voltages(&params, &home).unwrap(); // ≈ 0.123 V per leg
//! // A 10 ms controller period run as ten 1 ms plant steps.
//! let mut plant = Plant::new(&params, Integrator::Exponential, 1e-3, home, [0.0; 6]).unwrap();
//! for _ in 0..100 {
//!     plant.step(&volts, 0.01).unwrap();
//! }
//! assert!((plant.state().pose[2] - 0.25).abs() < 1e-6);
//! let outputs = plant.outputs(); // leg lengths (true and encoder-quantised), currents, forces
//! assert!(outputs.current_a.iter().all(|i| (i - volts[0] / 2.18).abs() < 1e-6));
//! ```

// Index loops over fixed 3- and 6-element arrays read like the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod backlash;
pub mod driver;
pub mod dynamics;
pub mod friction;
pub mod integrator;
pub mod kinematics;
pub mod limits;
pub mod linalg;
pub mod params;
pub mod plant;
pub mod stroke;
pub mod workspace;

pub use backlash::{Backlash, BacklashError, BacklashSensor};
pub use driver::{Driver, DriverError, MAX_PWM_BITS};
pub use dynamics::{ActuatorConstants, DynamicsTerms, Model};
pub use friction::{ScrewFriction, ScrewFrictionError, STICK_VELOCITY_TOLERANCE_M_S};
pub use integrator::{Integrator, UnknownIntegrator};
pub use kinematics::{
    euler_rate_matrix, forward_kinematics, inverse_kinematics, jacobian, jacobian_dot,
    orientation_quaternion, rotation_matrix, FkError, FkOptions, Geometry, LegKinematics,
};
pub use limits::{
    check_motion, check_pose, motor_force_needed_n, pose_clearances, segment_distance_m,
    ActuatorCapability, MechanismLimits, MotionViolation, PoseClearances, PoseViolation,
    SingularPose,
};
pub use linalg::{Mat3, Mat6, Vec3};
pub use params::{ParamError, Params};
pub use plant::{
    hold_voltages, DivergenceReason, EnergyLedger, ModelError, MotorCircuit, Plant, PlantError,
    PlantOptions, PlantOutputs, PlantState,
};
pub use stroke::{check_stroke, StrokeViolation};
pub use workspace::{heave_interval, HeaveInterval, HeaveSearch};
