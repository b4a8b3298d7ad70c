//! The hardware's limits, on every leg at once: `leg_stroke` (every leg within the parameter
//! set's stroke), `voltage_saturation` (every command within a fraction of the supply) and
//! `no_divergence` (the integrator did not blow up; always checked).

use super::{outcome, BoundContext, BoundOutcome, Family, FinalReference, SpecAt};
use crate::error::InputError;
use crate::format::sig4;
use crate::signals::{SampleRow, SignalGroup};
use serde::Deserialize;

/// The kinds as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum BoundSpec {
    /// Every leg stays within the parameter set's stroke at every sample.
    LegStroke {},
    /// Every commanded voltage stays within `± fraction · supply voltage` (default 1.0).
    VoltageSaturation {
        #[serde(default = "default_fraction")]
        max_fraction: f64,
    },
    /// The run completes without the integrator diverging (always checked; listing it is
    /// optional).
    NoDivergence {},
}

fn default_fraction() -> f64 {
    1.0
}

/// A resolved bound of this family.
#[derive(Debug, Clone, PartialEq)]
pub enum Bound {
    LegStroke,
    VoltageSaturation { max_fraction: f64 },
    NoDivergence,
}

/// What a bound of this family keeps of the samples.
#[derive(Debug, Clone)]
pub enum Check {
    /// `leg_stroke`: each leg's lowest and highest length.
    LegStroke {
        lowest_m: [f64; 6],
        highest_m: [f64; 6],
    },
    /// `voltage_saturation`: each leg's first largest `(|v|, t_s)`.
    VoltageSaturation { worst: [(f64, f64); 6] },
    /// `no_divergence` is judged on how the run ended.
    Ending,
}

impl Family for Bound {
    type Spec = BoundSpec;
    type Check = Check;

    fn resolve(spec: &BoundSpec, at: &SpecAt) -> Result<Vec<Bound>, InputError> {
        Ok(vec![match *spec {
            BoundSpec::LegStroke {} => Bound::LegStroke,
            BoundSpec::VoltageSaturation { max_fraction } => {
                at.finite(&[("max_fraction", Some(max_fraction))])?;
                at.non_negative("max_fraction", max_fraction)?;
                Bound::VoltageSaturation { max_fraction }
            }
            BoundSpec::NoDivergence {} => Bound::NoDivergence,
        }])
    }

    fn name(&self) -> String {
        match self {
            Bound::LegStroke => "leg_stroke",
            Bound::VoltageSaturation { .. } => "voltage_saturation",
            Bound::NoDivergence => "no_divergence",
        }
        .to_string()
    }

    fn check(&self, _: &FinalReference) -> Check {
        match self {
            Bound::LegStroke => Check::LegStroke {
                lowest_m: [f64::INFINITY; 6],
                highest_m: [f64::NEG_INFINITY; 6],
            },
            Bound::VoltageSaturation { .. } => Check::VoltageSaturation {
                worst: [(0.0, 0.0); 6],
            },
            Bound::NoDivergence => Check::Ending,
        }
    }

    fn push(check: &mut Check, row: &SampleRow) {
        match check {
            Check::LegStroke {
                lowest_m,
                highest_m,
            } => {
                let first = SignalGroup::LegLength.offset();
                for (leg, &length_m) in row[first..first + 6].iter().enumerate() {
                    lowest_m[leg] = lowest_m[leg].min(length_m);
                    highest_m[leg] = highest_m[leg].max(length_m);
                }
            }
            Check::VoltageSaturation { worst } => {
                let first = SignalGroup::Voltage.offset();
                for (leg, voltage_v) in row[first..first + 6].iter().enumerate() {
                    if voltage_v.abs() > worst[leg].0 {
                        worst[leg] = (voltage_v.abs(), row[0]);
                    }
                }
            }
            Check::Ending => {}
        }
    }

    fn finish(&self, check: Check, _: &SampleRow, context: &BoundContext) -> BoundOutcome {
        match (self, check) {
            (
                Bound::LegStroke,
                Check::LegStroke {
                    lowest_m,
                    highest_m,
                },
            ) => {
                let lowest = lowest_m.into_iter().fold(f64::INFINITY, f64::min);
                let highest = highest_m.into_iter().fold(f64::NEG_INFINITY, f64::max);
                leg_stroke(lowest, highest, context)
            }
            (&Bound::VoltageSaturation { max_fraction }, Check::VoltageSaturation { worst }) => {
                // The first leg with the largest |v| (legs in order, the first time in each).
                let mut overall = (0.0_f64, 0usize, 0.0_f64);
                for (leg, (voltage_v, t_s)) in worst.into_iter().enumerate() {
                    if voltage_v > overall.0 {
                        overall = (voltage_v, leg, t_s);
                    }
                }
                voltage_saturation(max_fraction, overall, context)
            }
            (bound, check) => unreachable!("{bound:?} is never judged with {check:?}"),
        }
    }

    fn verdict_on_ending(&self, context: &BoundContext) -> Option<BoundOutcome> {
        if *self != Bound::NoDivergence {
            return None;
        }
        let name = self.name();
        Some(match &context.divergence {
            None => outcome(
                name,
                Some(0.0),
                "no divergence",
                true,
                "no divergence".into(),
            ),
            Some(why) => outcome(
                name,
                None,
                "no divergence",
                false,
                format!("the plant diverged: {why}"),
            ),
        })
    }

    #[cfg(test)]
    fn on_trace(&self, trace: &crate::signals::Trace, context: &BoundContext) -> BoundOutcome {
        use crate::signals::SignalId;
        match *self {
            Bound::LegStroke => {
                let legs = (0..6).map(|c| SignalId::new(SignalGroup::LegLength, c));
                let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
                for leg in legs {
                    for v in trace.column(leg) {
                        lowest = lowest.min(v);
                        highest = highest.max(v);
                    }
                }
                leg_stroke(lowest, highest, context)
            }
            Bound::VoltageSaturation { max_fraction } => {
                let mut worst = (0.0_f64, 0usize, 0.0_f64);
                for leg in 0..6 {
                    for (t, v) in trace.series(SignalId::new(SignalGroup::Voltage, leg)) {
                        if v.abs() > worst.0 {
                            worst = (v.abs(), leg, t);
                        }
                    }
                }
                voltage_saturation(max_fraction, worst, context)
            }
            Bound::NoDivergence => unreachable!("judged on the ending"),
        }
    }

    #[cfg(test)]
    fn examples() -> Vec<Bound> {
        vec![
            Bound::LegStroke,
            Bound::VoltageSaturation { max_fraction: 0.9 },
            Bound::VoltageSaturation { max_fraction: 1.0 },
            Bound::NoDivergence,
        ]
    }
}

/// `leg_stroke`, given the lowest and highest length of any leg.
fn leg_stroke(lowest: f64, highest: f64, context: &BoundContext) -> BoundOutcome {
    let margin_m = (lowest - context.stroke_min_m).min(context.stroke_max_m - highest);
    let expected = format!(
        "within [{}, {}] m",
        sig4(context.stroke_min_m),
        sig4(context.stroke_max_m)
    );
    let message = format!(
        "leg lengths span [{}, {}] m, expected {expected}",
        sig4(lowest),
        sig4(highest)
    );
    let name = Bound::LegStroke.name();
    outcome(name, Some(margin_m), &expected, margin_m >= 0.0, message)
}

/// `voltage_saturation`, given the largest |v| `(|v|, leg index, t_s)`.
fn voltage_saturation(
    max_fraction: f64,
    (voltage_v, leg, t_s): (f64, usize, f64),
    context: &BoundContext,
) -> BoundOutcome {
    let limit_v = max_fraction * context.supply_v;
    let expected = format!(
        "≤ {} V ({} × supply {} V)",
        sig4(limit_v),
        sig4(max_fraction),
        sig4(context.supply_v)
    );
    let message = format!(
        "voltage max |v| = {} V (leg {} at t = {} s), expected {expected}",
        sig4(voltage_v),
        leg + 1,
        sig4(t_s)
    );
    let name = Bound::VoltageSaturation { max_fraction }.name();
    outcome(
        name,
        Some(voltage_v),
        &expected,
        voltage_v <= limit_v,
        message,
    )
}
