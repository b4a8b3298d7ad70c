//! Rate and acceleration of a sampled reference, for the feed-forward laws.
//!
//! The controller receives reference leg lengths only (quantised to 1 µm), so their rate and
//! acceleration are estimated from successive samples, one channel per leg:
//! - `cutoff_hz = 0`: backward differences, `ṙ_k = (r_k − r_k−1)/T`, `r̈_k = (ṙ_k − ṙ_k−1)/T`
//!   (one quantisation step of 1 µm at T = 1 ms is 1 mm/s and 1 m/s² of noise);
//! - `cutoff_hz = f > 0`: a critically damped second-order tracking filter with `ω = 2πf`,
//!   `a_k = ω²·(r_k − x_k−1) − 2ω·v_k−1`, `v_k = v_k−1 + T·a_k`, `x_k = x_k−1 + T·v_k`
//!   (semi-implicit Euler), giving `ṙ ≈ v_k` and `r̈ ≈ a_k`. For a ramp of slope s it settles to
//!   `v = s` with a lag of `2/ω`; it is stable for `ωT < 0.83`, and configurations must keep
//!   `ωT ≤ 0.5`.
//!
//! The first sample initialises the state (`x = r`, rates 0), so a run starts without a kick.

use core::f32::consts::PI;

/// Largest `ω·T` a configuration may ask for (stability needs < 0.83).
pub const MAX_OMEGA_PERIOD: f32 = 0.5;

/// Rate and acceleration estimates of six reference channels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceRate {
    period_s: f32,
    omega_rad_s: f32,
    position: [f32; 6],
    rate: [f32; 6],
    acceleration: [f32; 6],
    started: bool,
}

impl ReferenceRate {
    /// A filter for the sampling period `period_s` and bandwidth `cutoff_hz` (0: differences).
    pub fn new(period_s: f32, cutoff_hz: f32) -> Self {
        ReferenceRate {
            period_s,
            omega_rad_s: 2.0 * PI * cutoff_hz,
            position: [0.0; 6],
            rate: [0.0; 6],
            acceleration: [0.0; 6],
            started: false,
        }
    }

    /// True when `cutoff_hz` is finite, ≥ 0 and keeps `2π·cutoff_hz·period_s ≤` [`MAX_OMEGA_PERIOD`].
    pub fn cutoff_is_valid(period_s: f32, cutoff_hz: f32) -> bool {
        cutoff_hz.is_finite()
            && cutoff_hz >= 0.0
            && 2.0 * PI * cutoff_hz * period_s <= MAX_OMEGA_PERIOD
    }

    /// Feeds sample k; returns `(rate, acceleration)` per channel (units of the reference per s
    /// and per s²).
    pub fn update(&mut self, reference: &[f32; 6]) -> ([f32; 6], [f32; 6]) {
        if !self.started {
            self.started = true;
            self.position = *reference;
            self.rate = [0.0; 6];
            self.acceleration = [0.0; 6];
            return (self.rate, self.acceleration);
        }
        let t = self.period_s;
        let w = self.omega_rad_s;
        for i in 0..6 {
            if w > 0.0 {
                let acceleration =
                    w * w * (reference[i] - self.position[i]) - 2.0 * w * self.rate[i];
                self.rate[i] += t * acceleration;
                self.position[i] += t * self.rate[i];
                self.acceleration[i] = acceleration;
            } else {
                let rate = (reference[i] - self.position[i]) / t;
                self.acceleration[i] = (rate - self.rate[i]) / t;
                self.rate[i] = rate;
                self.position[i] = reference[i];
            }
        }
        (self.rate, self.acceleration)
    }

    /// Back to the state after construction.
    pub fn reset(&mut self) {
        self.position = [0.0; 6];
        self.rate = [0.0; 6];
        self.acceleration = [0.0; 6];
        self.started = false;
    }
}
