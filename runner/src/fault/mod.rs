//! Fault injection (scenario key `faults:`): sensor noise, encoder resolution and measurement
//! delay, dropped / corrupted / delayed link frames, stuck or weakened actuators, supply sag
//! and payload changes. Everything is drawn from the scenario's `seed:` with [`rng::Rng`], so
//! the same seed gives the same run bit for bit. Every fault that fires is an event on the
//! MCAP `/faults` channel, and the counts go into summary.json (`faults`).

pub mod link;
pub mod rng;
pub mod schema;

use crate::error::InputError;
use rng::{Rng, Stream};
use schema::{FaultsSpec, LinkDirection, LinkFaultSpec};
use serde::Serialize;
use serde_saphyr::Spanned;
use std::collections::VecDeque;
use std::path::Path;
use stewart_model::{Params, Plant};

/// A link fault after checks.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkFault {
    pub probability: f64,
    /// Sorted sample indices k hit on their first transmission.
    pub at_samples: Vec<u64>,
    pub direction: LinkDirection,
    /// Bits flipped (`corrupt`) or lateness in seconds (`delay`).
    pub bits: u32,
    pub delay_s: f64,
}

impl LinkFault {
    pub fn hits_direction(&self, to_controller: bool) -> bool {
        match self.direction {
            LinkDirection::Both => true,
            LinkDirection::ToController => to_controller,
            LinkDirection::ToPlant => !to_controller,
        }
    }
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinkFaults {
    pub drop: Option<LinkFault>,
    pub corrupt: Option<LinkFault>,
    pub delay: Option<LinkFault>,
}

impl LinkFaults {
    pub fn is_empty(&self) -> bool {
        self.drop.is_none() && self.corrupt.is_none() && self.delay.is_none()
    }
}

/// What an actuator fault does from its time on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ActuatorEffect {
    StuckV(f64),
    DriveGain(f64),
    TorqueConstantScale(f64),
    ExtraFriction(f64),
}

#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorFault {
    /// 0-based legs the fault hits, ascending, each once.
    pub legs: Vec<usize>,
    pub from_s: f64,
    pub effect: ActuatorEffect,
}

/// The faults of one scenario, checked.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultPlan {
    pub noise_leg_length_m: Option<[f64; 6]>,
    pub encoder_counts_per_rev: Option<u32>,
    pub delay_samples: u32,
    pub link: LinkFaults,
    pub actuator: Vec<ActuatorFault>,
    /// `(at_s, supply_v)`, sorted by time.
    pub supply: Vec<(f64, f64)>,
    /// `(at_s, added_mass_kg)`, sorted by time.
    pub payload: Vec<(f64, f64)>,
}

impl FaultPlan {
    pub fn is_empty(&self) -> bool {
        *self == FaultPlan::default()
    }

    /// Parameter changes known before the run (the encoder resolution).
    pub fn adjust_params(&self, params: &mut Params) {
        if let Some(counts) = self.encoder_counts_per_rev {
            params.drive.encoder_counts_per_motor_rev = counts;
        }
    }
}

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

fn at(file: &Path, referenced: serde_saphyr::Location, message: String) -> InputError {
    InputError::new(file, message).at(referenced.line(), referenced.column())
}

fn check_time(
    file: &Path,
    loc: serde_saphyr::Location,
    key: &str,
    t: f64,
) -> Result<(), InputError> {
    if t.is_finite() && t >= 0.0 {
        Ok(())
    } else {
        Err(at(file, loc, format!("`{key}` = {t} must be a time ≥ 0 s"))
            .help("give the time from the start of the run in seconds"))
    }
}

fn link_fault(
    file: &Path,
    spec: &Spanned<LinkFaultSpec>,
    key: &str,
) -> Result<LinkFault, InputError> {
    let s = &spec.value;
    let loc = spec.referenced;
    if !(0.0..=1.0).contains(&s.probability) {
        return Err(at(
            file,
            loc,
            format!(
                "`faults.link.{key}.probability` = {} is not in [0, 1]",
                s.probability
            ),
        )
        .help("give the chance per frame, e.g. 0.01"));
    }
    let bits = match (key, s.bits) {
        ("corrupt", None) => 1,
        ("corrupt", Some(b)) if (1..=32).contains(&b) => b,
        ("corrupt", Some(b)) => {
            return Err(at(
                file,
                loc,
                format!("`faults.link.corrupt.bits` = {b} is not in 1..=32"),
            )
            .help("flip a few bits per frame (1–3 are always caught by the CRC-16)"))
        }
        (_, Some(_)) => {
            return Err(at(
                file,
                loc,
                format!("`bits` belongs to `faults.link.corrupt`, not `{key}`"),
            )
            .help("remove `bits` here"))
        }
        _ => 0,
    };
    let delay_s = match (key, s.delay_s) {
        ("delay", Some(d)) if d.is_finite() && d > 0.0 => d,
        ("delay", _) => {
            return Err(at(
                file,
                loc,
                "`faults.link.delay` needs `delay_s` > 0".to_string(),
            )
            .help("give how late the frame arrives, e.g. `delay_s: 0.002`"))
        }
        (_, Some(_)) => {
            return Err(at(
                file,
                loc,
                format!("`delay_s` belongs to `faults.link.delay`, not `{key}`"),
            )
            .help("remove `delay_s` here"))
        }
        _ => 0.0,
    };
    if s.probability == 0.0 && s.at_samples.is_empty() {
        return Err(at(file, loc, format!("`faults.link.{key}` never fires"))
            .help("give `probability` > 0 or a list `at_samples: [k, ...]`"));
    }
    let mut at_samples = s.at_samples.clone();
    at_samples.sort_unstable();
    at_samples.dedup();
    Ok(LinkFault {
        probability: s.probability,
        at_samples,
        direction: s.direction,
        bits,
        delay_s,
    })
}

/// The 0-based legs of an actuator fault from its `legs:` (numbered 1..6). Without `legs:`
/// a motor-model fault hits every leg; a voltage fault must name its legs.
pub(crate) fn actuator_legs(
    file: &Path,
    entry: serde_saphyr::Location,
    legs: Option<&Spanned<Vec<u8>>>,
    required: bool,
) -> Result<Vec<usize>, InputError> {
    let Some(legs) = legs else {
        if required {
            return Err(at(
                file,
                entry,
                "`stuck_v` and `drive_gain` need `legs`: the legs (1 to 6) the fault hits"
                    .to_string(),
            )
            .help("e.g. `legs: [1]`"));
        }
        return Ok((0..6).collect());
    };
    let loc = legs.referenced;
    if legs.value.is_empty() {
        return Err(at(file, loc, "`legs` is empty".to_string())
            .help("list the legs (1 to 6) the fault hits, e.g. `legs: [3]`, or remove `legs` for a motor fault on every leg"));
    }
    let mut out: Vec<usize> = Vec::with_capacity(legs.value.len());
    for &leg in &legs.value {
        if !(1..=6).contains(&leg) {
            return Err(at(
                file,
                loc,
                format!("`legs` = {:?}: leg {leg} does not exist", legs.value),
            )
            .help("legs are numbered 1 to 6, e.g. `legs: [3]`"));
        }
        let index = usize::from(leg) - 1;
        if out.contains(&index) {
            return Err(at(
                file,
                loc,
                format!("`legs` = {:?}: leg {leg} is listed twice", legs.value),
            )
            .help("list each leg once"));
        }
        out.push(index);
    }
    out.sort_unstable();
    Ok(out)
}

/// Checks the `faults:` section (`period_s`: the controller period, for `delay_s`; `periods`:
/// the run's controller periods, the longest sensor delay that can show in it).
pub fn resolve(
    file: &Path,
    spec: &FaultsSpec,
    period_s: f64,
    periods: u64,
) -> Result<FaultPlan, InputError> {
    let mut plan = FaultPlan::default();
    if let Some(noise) = &spec.sensor.noise_leg_length_m {
        let values = noise.value.values();
        if values.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(at(
                file,
                noise.referenced,
                format!("`faults.sensor.noise_leg_length_m` = {values:?} must be ≥ 0"),
            )
            .help("give the noise σ in metres, one value or six (one per leg)"));
        }
        plan.noise_leg_length_m = Some(values);
    }
    if let Some(counts) = &spec.sensor.encoder_counts_per_rev {
        if counts.value == 0 {
            return Err(at(
                file,
                counts.referenced,
                "`faults.sensor.encoder_counts_per_rev` must be ≥ 1".to_string(),
            )
            .help("give the encoder's counts per motor revolution, e.g. 64"));
        }
        plan.encoder_counts_per_rev = Some(counts.value);
    }
    match (&spec.sensor.delay_samples, &spec.sensor.delay_s) {
        (Some(_), Some(d)) => {
            return Err(at(
                file,
                d.referenced,
                "give `delay_samples` or `delay_s`, not both".to_string(),
            )
            .help("remove one of them"))
        }
        (Some(n), None) => {
            if u64::from(n.value) > periods {
                return Err(at(file, n.referenced, format!("`faults.sensor.delay_samples` = {} is longer than the run ({periods} controller periods)", n.value))
                    .help(format!("give at most {periods} (the delay is held in memory, one reading per sample)")));
            }
            plan.delay_samples = n.value;
        }
        (None, Some(d)) => {
            let delay_periods = d.value / period_s;
            if !(d.value.is_finite() && d.value >= 0.0)
                || (delay_periods - delay_periods.round()).abs() > 1e-6
            {
                return Err(at(file, d.referenced, format!("`faults.sensor.delay_s` = {} s is not a whole number of controller periods ({period_s} s)", d.value))
                    .help("give a multiple of controller.period_s, or use `delay_samples`"));
            }
            if delay_periods.round() > periods as f64 {
                return Err(at(file, d.referenced, format!("`faults.sensor.delay_s` = {} s is longer than the run ({periods} controller periods of {period_s} s)", d.value))
                    .help("give at most `duration_s` (the delay is held in memory, one reading per sample)"));
            }
            plan.delay_samples = delay_periods.round() as u32;
        }
        (None, None) => {}
    }
    let link = &spec.link;
    plan.link = LinkFaults {
        drop: link
            .drop
            .as_ref()
            .map(|s| link_fault(file, s, "drop"))
            .transpose()?,
        corrupt: link
            .corrupt
            .as_ref()
            .map(|s| link_fault(file, s, "corrupt"))
            .transpose()?,
        delay: link
            .delay
            .as_ref()
            .map(|s| link_fault(file, s, "delay"))
            .transpose()?,
    };
    for entry in &spec.actuator {
        let s = &entry.value;
        let loc = entry.referenced;
        check_time(file, loc, "faults.actuator.from_s", s.from_s)?;
        let effects = [
            s.stuck_v.map(ActuatorEffect::StuckV),
            s.drive_gain.map(ActuatorEffect::DriveGain),
            s.torque_constant_scale
                .map(ActuatorEffect::TorqueConstantScale),
            s.extra_friction_nm_s_per_rad
                .map(ActuatorEffect::ExtraFriction),
        ];
        let mut given = effects.iter().flatten();
        let (Some(&effect), None) = (given.next(), given.next()) else {
            return Err(at(file, loc, "an actuator fault needs exactly one of `stuck_v`, `drive_gain`, `torque_constant_scale`, `extra_friction_nm_s_per_rad`".to_string())
                .help("split it into one entry per effect"));
        };
        let (valid, legs_required) = match effect {
            ActuatorEffect::StuckV(v) => (v.is_finite(), true),
            ActuatorEffect::DriveGain(g) => (g.is_finite() && g >= 0.0, true),
            ActuatorEffect::TorqueConstantScale(k) => (k.is_finite() && k > 0.0, false),
            ActuatorEffect::ExtraFriction(b) => (b.is_finite() && b >= 0.0, false),
        };
        if !valid {
            return Err(at(file, loc, format!("actuator fault {effect:?} is out of range"))
                .help("stuck_v: a finite voltage; drive_gain ≥ 0; torque_constant_scale > 0; extra_friction_nm_s_per_rad ≥ 0"));
        }
        let legs = actuator_legs(file, loc, s.legs.as_ref(), legs_required)?;
        plan.actuator.push(ActuatorFault {
            legs,
            from_s: s.from_s,
            effect,
        });
    }
    for step in &spec.supply {
        check_time(file, step.referenced, "faults.supply.at_s", step.value.at_s)?;
        if !(step.value.voltage_v.is_finite() && step.value.voltage_v > 0.0) {
            return Err(at(
                file,
                step.referenced,
                format!(
                    "`faults.supply.voltage_v` = {} must be > 0",
                    step.value.voltage_v
                ),
            )
            .help("give the sagged supply voltage in volts"));
        }
        plan.supply.push((step.value.at_s, step.value.voltage_v));
    }
    for step in &spec.payload {
        check_time(
            file,
            step.referenced,
            "faults.payload.at_s",
            step.value.at_s,
        )?;
        if !step.value.mass_kg.is_finite() {
            return Err(at(
                file,
                step.referenced,
                "`faults.payload.mass_kg` must be finite".to_string(),
            )
            .help("give the added mass in kg (negative removes mass)"));
        }
        plan.payload.push((step.value.at_s, step.value.mass_kg));
    }
    plan.supply.sort_by(|a, b| a.0.total_cmp(&b.0));
    plan.payload.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(plan)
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
    pub fn new(plan: &'a FaultPlan, nominal: &Params, seed: u64) -> Result<Self, String> {
        let mut history = VecDeque::new();
        history
            .try_reserve(plan.delay_samples as usize + 1)
            .map_err(|e| {
                format!(
                    "cannot hold {} delayed sensor readings: {e}",
                    plan.delay_samples
                )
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
    pub fn change_plant(&mut self, t_s: f64, plant: &mut Plant) -> Result<(), String> {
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
        plant.set_params(&params).map_err(|e| {
            format!(
                "fault injection at t = {} s: {e}",
                crate::format::seconds(t_s)
            )
        })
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
