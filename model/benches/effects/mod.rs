//! The plant-effect cases the benchmarks compare (`plant.rs`'s `plant_effects`,
//! `effects_ratio.rs`) and their closed loop: a proportional leg controller tracking a 2 mm,
//! 2 Hz sine on every leg at 1 kHz, one cycle of the sine at a time.

use std::hint::black_box;

use stewart_model::{
    hold_voltages, Backlash, Driver, Integrator, Params, Plant, PlantOptions, ScrewFriction,
};

/// The controller periods of one cycle of the 2 Hz sine at 1 kHz.
pub const SINE_PERIODS: u64 = 500;

/// Each effect case, `off` first. Screw friction of lab 5's size (`F_c` = 15 N, `F_s` = 25 N,
/// `v_s` = 0.5 mm/s on every leg); the driver, a 0.1 A current limit with 10-bit PWM (in the
/// sine the limit holds the legs in 56 % of the periods); friction with the driver at 0.2 A
/// (0.1 A is below the friction's breakaway current, so the legs would stay stuck; at 0.2 A
/// they slip in 97 % of the periods and the limit holds in 27 %); backlash, 0.1 mm on every leg
/// with the 10-bit PWM; all on, friction with the 0.2 A driver and that backlash.
pub fn cases() -> [(&'static str, PlantOptions); 6] {
    let friction = ScrewFriction {
        coulomb_n: [15.0; 6],
        static_n: [25.0; 6],
        stribeck_velocity_m_s: [5e-4; 6],
    };
    let driver = Driver {
        current_limit_a: [0.1; 6],
        pwm_bits: [10; 6],
        ..Driver::default()
    };
    let driver_with_friction = Driver {
        current_limit_a: [0.2; 6],
        ..driver
    };
    let backlash = Backlash {
        width_m: [1e-4; 6],
        ..Backlash::default()
    };
    [
        ("off", PlantOptions::default()),
        (
            "screw_friction",
            PlantOptions {
                screw_friction: friction,
                ..PlantOptions::default()
            },
        ),
        (
            "driver",
            PlantOptions {
                driver,
                ..PlantOptions::default()
            },
        ),
        (
            "friction_and_driver",
            PlantOptions {
                screw_friction: friction,
                driver: driver_with_friction,
                ..PlantOptions::default()
            },
        ),
        (
            "backlash",
            PlantOptions {
                backlash,
                driver: Driver {
                    pwm_bits: [10; 6],
                    ..Driver::default()
                },
                ..PlantOptions::default()
            },
        ),
        (
            "all_on",
            PlantOptions {
                screw_friction: friction,
                driver: driver_with_friction,
                backlash,
                ..PlantOptions::default()
            },
        ),
    ]
}

/// A plant at home under `options`: exponential at h = 1 ms, no current at the start.
pub fn plant_at_home(params: &Params, options: PlantOptions) -> Plant {
    let home = params.home.as_pose();
    Plant::with_options(
        params,
        Integrator::Exponential,
        1e-3,
        home,
        [0.0; 6],
        options,
    )
    .unwrap()
}

/// The closed loop of the sine: the hold voltages plus 2000 V/m of leg-length error, clamped
/// to ±12 V.
pub struct SineLoop {
    hold_v: [f64; 6],
    home_legs_m: [f64; 6],
}

impl SineLoop {
    /// The loop and its plant under `options` after one whole cycle from home, where every
    /// cycle after starts (the sine's phase is 0 again).
    pub fn warmed(params: &Params, options: PlantOptions) -> (SineLoop, Plant) {
        let mut plant = plant_at_home(params, options);
        let sine = SineLoop {
            hold_v: hold_voltages(params, &params.home.as_pose()).unwrap(),
            home_legs_m: plant.outputs().leg_length_m,
        };
        sine.cycle(&mut plant);
        (sine, plant)
    }

    /// One cycle of the sine: [`SINE_PERIODS`] controller periods.
    pub fn cycle(&self, plant: &mut Plant) {
        for k in 0..SINE_PERIODS {
            let legs = plant.outputs().measured_leg_length_m;
            let target = 0.002 * (2.0 * std::f64::consts::PI * 2.0 * 1e-3 * k as f64).sin();
            let command: [f64; 6] = std::array::from_fn(|i| {
                (self.hold_v[i] + 2000.0 * (self.home_legs_m[i] + target - legs[i]))
                    .clamp(-12.0, 12.0)
            });
            plant.step(black_box(&command), black_box(1e-3)).unwrap();
        }
    }
}
