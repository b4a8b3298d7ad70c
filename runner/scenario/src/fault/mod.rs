//! Fault injection plans (scenario key `faults:`): sensor noise, encoder resolution and
//! measurement delay, dropped / corrupted / delayed link frames, stuck or weakened actuators,
//! supply sag and payload changes, checked and resolved into a [`FaultPlan`]. Everything is
//! drawn from the scenario's `seed:` with [`rng::Rng`], so the same seed gives the same run bit
//! for bit. stewart-exec's `fault` module applies the plan while a run goes; every fault that
//! fires is an event on the MCAP `/faults` channel, and the counts go into summary.json
//! (`faults`).

pub mod rng;
pub mod schema;

use crate::error::InputError;
use schema::{FaultsSpec, LinkDirection, LinkFaultSpec};
use serde_saphyr::Spanned;
use std::path::Path;
use stewart_model::Params;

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
