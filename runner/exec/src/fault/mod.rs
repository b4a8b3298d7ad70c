//! The faults while a run goes: the plant-side faults (measurement noise and delay, actuator
//! voltage faults, model changes at their times) here and the link faults in [`link`], both
//! drawn from the scenario's `seed:` and both counting and reporting every fault that fires.

pub mod link;

use serde::Serialize;
use std::collections::VecDeque;
use stewart_model::{Params, Plant};
use stewart_scenario::fault::rng::{Rng, Stream};
use stewart_scenario::fault::{ActuatorEffect, FaultPlan};

/// Counts of the faults that fired during a run (summary.json `faults`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct FaultCounts {
    pub noisy_samples: u64,
    pub delayed_measurements: u64,
    pub dropped_frames: u64,
    /// Corrupted frames the CRC or COBS check caught.
    pub corrupted_frames: u64,
    /// Corrupted frames that still decoded (CRC collision) and were used.
    pub undetected_corruptions: u64,
    pub delayed_frames: u64,
    /// PlantSamples sent again (PROTOCOL.md §5.4) after a lost, corrupted or late frame.
    pub retransmissions: u64,
    /// Actuator, supply and payload changes applied.
    pub plant_changes: u64,
}

impl FaultCounts {
    /// The plant-side and link-side counts together.
    pub fn merged(&self, link: &FaultCounts) -> FaultCounts {
        FaultCounts {
            noisy_samples: self.noisy_samples + link.noisy_samples,
            delayed_measurements: self.delayed_measurements + link.delayed_measurements,
            dropped_frames: self.dropped_frames + link.dropped_frames,
            corrupted_frames: self.corrupted_frames + link.corrupted_frames,
            undetected_corruptions: self.undetected_corruptions + link.undetected_corruptions,
            delayed_frames: self.delayed_frames + link.delayed_frames,
            retransmissions: self.retransmissions + link.retransmissions,
            plant_changes: self.plant_changes + link.plant_changes,
        }
    }
}

/// One fault that fired, for the `/faults` channel.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultEvent {
    pub t_s: f64,
    /// `drop`, `corrupt`, `delay`, `retransmission`, `actuator`, `supply`, `payload`.
    pub kind: &'static str,
    pub detail: String,
    /// The fault's size where it has one (bits, seconds, volts, kilograms), else 0.
    pub value: f64,
}

/// A change of the plant's parameters at a time (supply, payload, a motor on some legs).
#[derive(Debug, Clone, Copy)]
enum PlantChange<'a> {
    Supply {
        voltage_v: f64,
    },
    Payload {
        added_mass_kg: f64,
    },
    /// K_t and K_b of the motors on `legs` scaled together (`Params::leg_motors`).
    TorqueConstantScale {
        legs: &'a [usize],
        scale: f64,
    },
    /// Motor viscous friction added on `legs`, N·m·s/rad.
    ExtraFriction {
        legs: &'a [usize],
        added: f64,
    },
}

impl PlantChange<'_> {
    /// `params` with this change applied (payload relative to `nominal`).
    fn apply(&self, nominal: &Params, params: &mut Params) {
        let motors = &mut params.leg_motors;
        match *self {
            PlantChange::Supply { voltage_v } => params.drive.supply_voltage_v = voltage_v,
            PlantChange::Payload { added_mass_kg } => {
                params.platform.mass_kg = nominal.platform.mass_kg + added_mass_kg
            }
            PlantChange::TorqueConstantScale { legs, scale } => {
                for &leg in legs {
                    motors.torque_constant_scale[leg] *= scale;
                }
            }
            PlantChange::ExtraFriction { legs, added } => {
                for &leg in legs {
                    motors.extra_viscous_friction_nm_s_per_rad[leg] += added;
                }
            }
        }
    }

    /// The `/faults` event kind, the detail text and the value.
    fn describe(&self) -> (&'static str, String, f64) {
        let numbered = |legs: &[usize]| legs.iter().map(|l| l + 1).collect::<Vec<_>>();
        match *self {
            PlantChange::Supply { voltage_v } => {
                ("supply", format!("supply = {voltage_v}"), voltage_v)
            }
            PlantChange::Payload { added_mass_kg } => (
                "payload",
                format!("payload = {added_mass_kg}"),
                added_mass_kg,
            ),
            PlantChange::TorqueConstantScale { legs, scale } => (
                "actuator",
                format!(
                    "torque_constant_scale = {scale} on legs {:?}",
                    numbered(legs)
                ),
                scale,
            ),
            PlantChange::ExtraFriction { legs, added } => (
                "actuator",
                format!("extra_friction = {added} on legs {:?}", numbered(legs)),
                added,
            ),
        }
    }
}

/// A fault that could not be set up or applied: that run's error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaultError {
    /// The delayed sensor readings cannot be allocated.
    #[error("cannot hold {delay_samples} delayed sensor readings: {source}")]
    DelayBuffer {
        delay_samples: u32,
        source: std::collections::TryReserveError,
    },
    /// The model refused the parameters of a plant change at `t_s`.
    #[error("fault injection at t = {} s: {source}", stewart_scenario::format::seconds(*t_s))]
    PlantChange {
        t_s: f64,
        source: stewart_model::ModelError,
    },
}

/// The plant-side faults while a run goes: measurement noise and delay, actuator voltage
/// faults, and the model changes (supply, payload, motor constants) at their times.
pub struct PlantFaults<'a> {
    plan: &'a FaultPlan,
    nominal: Params,
    noise: Rng,
    history: VecDeque<[f64; 6]>,
    /// Model changes sorted by time; those before `next_change` are applied.
    changes: Vec<(f64, PlantChange<'a>)>,
    next_change: usize,
    pub counts: FaultCounts,
    pub events: Vec<FaultEvent>,
}

impl<'a> PlantFaults<'a> {
    /// Fails (that run's error) when the delayed readings cannot be allocated.
    pub fn new(plan: &'a FaultPlan, nominal: &Params, seed: u64) -> Result<Self, FaultError> {
        let mut history = VecDeque::new();
        history
            .try_reserve(plan.delay_samples as usize + 1)
            .map_err(|source| FaultError::DelayBuffer {
                delay_samples: plan.delay_samples,
                source,
            })?;
        let mut changes: Vec<(f64, PlantChange<'a>)> = Vec::new();
        changes.extend(
            plan.supply
                .iter()
                .map(|&(t, voltage_v)| (t, PlantChange::Supply { voltage_v })),
        );
        changes.extend(
            plan.payload
                .iter()
                .map(|&(t, added_mass_kg)| (t, PlantChange::Payload { added_mass_kg })),
        );
        for fault in &plan.actuator {
            let legs = fault.legs.as_slice();
            match fault.effect {
                ActuatorEffect::TorqueConstantScale(scale) => changes.push((
                    fault.from_s,
                    PlantChange::TorqueConstantScale { legs, scale },
                )),
                ActuatorEffect::ExtraFriction(added) => {
                    changes.push((fault.from_s, PlantChange::ExtraFriction { legs, added }))
                }
                ActuatorEffect::StuckV(_) | ActuatorEffect::DriveGain(_) => {}
            }
        }
        // Stable: changes at the same time apply in the order they are written.
        changes.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(PlantFaults {
            plan,
            nominal: nominal.clone(),
            noise: Rng::new(seed, Stream::SensorNoise),
            history,
            changes,
            next_change: 0,
            counts: FaultCounts::default(),
            events: Vec::new(),
        })
    }

    /// Applies the model changes due at `t_s` (supply, payload, motor constants).
    pub fn change_plant(&mut self, t_s: f64, plant: &mut Plant) -> Result<(), FaultError> {
        let due = self.changes[self.next_change..]
            .iter()
            .take_while(|c| c.0 <= t_s + 1e-12)
            .count();
        if due == 0 {
            return Ok(());
        }
        self.next_change += due;
        // The parameters are rebuilt from the nominal set and every change so far.
        let mut params = self.nominal.clone();
        for (_, change) in &self.changes[..self.next_change] {
            change.apply(&self.nominal, &mut params);
        }
        for (_, change) in &self.changes[self.next_change - due..self.next_change] {
            let (kind, detail, value) = change.describe();
            self.counts.plant_changes += 1;
            self.events.push(FaultEvent {
                t_s,
                kind,
                detail,
                value,
            });
        }
        plant
            .set_params(&params)
            .map_err(|source| FaultError::PlantChange { t_s, source })
    }

    /// What the controller receives for the measured leg lengths: delayed, then noisy.
    pub fn sense(&mut self, measured_m: &[f64; 6]) -> [f64; 6] {
        let delay = self.plan.delay_samples as usize;
        let mut sensed = *measured_m;
        if delay > 0 {
            self.history.push_back(*measured_m);
            if self.history.len() > delay + 1 {
                self.history.pop_front();
            }
            // Until `delay` samples exist the oldest one stands in (the sensor's first reading).
            sensed = self.history[0];
            self.counts.delayed_measurements += 1;
        }
        if let Some(sigma) = &self.plan.noise_leg_length_m {
            for (value, s) in sensed.iter_mut().zip(sigma) {
                *value += s * self.noise.standard_normal();
            }
            self.counts.noisy_samples += 1;
        }
        sensed
    }

    /// The voltages the motors get for the commanded ones at `t_s` (stuck or weak drives).
    pub fn actuate(&mut self, t_s: f64, commanded_v: &[f64; 6]) -> [f64; 6] {
        let mut applied = *commanded_v;
        for fault in &self.plan.actuator {
            if t_s + 1e-12 < fault.from_s {
                continue;
            }
            for &leg in &fault.legs {
                match fault.effect {
                    ActuatorEffect::StuckV(v) => applied[leg] = v,
                    ActuatorEffect::DriveGain(g) => applied[leg] *= g,
                    ActuatorEffect::TorqueConstantScale(_) | ActuatorEffect::ExtraFriction(_) => {}
                }
            }
        }
        applied
    }

    /// Events of voltage faults as they start (one each), for the `/faults` channel.
    pub fn note_actuator_starts(&mut self, t_s: f64, period_s: f64) {
        for fault in &self.plan.actuator {
            let starts_now = fault.from_s <= t_s + 1e-12 && fault.from_s > t_s - period_s + 1e-12;
            if !starts_now {
                continue;
            }
            let (what, value) = match fault.effect {
                ActuatorEffect::StuckV(v) => ("stuck_v", v),
                ActuatorEffect::DriveGain(g) => ("drive_gain", g),
                ActuatorEffect::TorqueConstantScale(_) | ActuatorEffect::ExtraFriction(_) => {
                    continue
                }
            };
            {
                self.counts.plant_changes += 1;
                let legs: Vec<usize> = fault.legs.iter().map(|l| l + 1).collect();
                self.events.push(FaultEvent {
                    t_s,
                    kind: "actuator",
                    detail: format!("{what} = {value} on legs {legs:?}"),
                    value,
                });
            }
        }
    }
}
