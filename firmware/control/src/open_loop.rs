//! Open-loop voltage sources (paper Figs. 4–6), run through the same controller path as the PID.
//!
//! They ignore the measurements and depend only on the sample time `t_s`:
//! - [`OpenLoopConfig::Constant`]: `u_i(t) = V_i`;
//! - [`OpenLoopConfig::Step`]: `u_i(t) = before_i` for `t < time_s`, `after_i` for `t ≥ time_s`;
//! - [`OpenLoopConfig::Schedule`]: per leg up to [`MAX_BREAKPOINTS`] breakpoints `(t_j, V_j)` with
//!   strictly increasing `t_j`; before the first breakpoint the first voltage, after the last the
//!   last voltage, between them [`Interpolation::Hold`] (`V_j` for `t_j ≤ t < t_j+1`) or
//!   [`Interpolation::Linear`] (`V_j + (V_j+1 − V_j)·(t − t_j)/(t_j+1 − t_j)`).
//!
//! The plant saturates at its supply voltage; the sources do not clamp.

use crate::codec::{CodecError, ConfigCodec, ConfigReader, ConfigWriter};
use crate::{require_finite, ConfigError, ControlInput, ControlLaw, Controller, LEG_COUNT};

/// Capacity of one leg's schedule.
pub const MAX_BREAKPOINTS: usize = 8;

/// Largest encoded [`OpenLoopConfig`] body: source, interpolation, and per leg a count and
/// `MAX_BREAKPOINTS` pairs of f32.
pub const MAX_ENCODED_BYTES: usize = 2 + LEG_COUNT * (1 + MAX_BREAKPOINTS * 8);

/// Six values, one per leg. In YAML either one number (the same for every leg) or a list of six.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegValues(pub [f32; LEG_COUNT]);

/// One breakpoint of a schedule.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Breakpoint {
    /// Time, s.
    pub t_s: f32,
    /// Voltage from this time on, V.
    pub voltage_v: f32,
}

/// Up to [`MAX_BREAKPOINTS`] breakpoints of one leg (fixed capacity, no allocation). In YAML a list
/// of `{t_s, voltage_v}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegSchedule {
    points: [Breakpoint; MAX_BREAKPOINTS],
    len: u8,
}

impl LegSchedule {
    /// A schedule from breakpoints; `None` when there are more than [`MAX_BREAKPOINTS`].
    /// Ordering and finiteness are checked by [`OpenLoopConfig::validate`].
    pub fn new(points: &[Breakpoint]) -> Option<Self> {
        if points.len() > MAX_BREAKPOINTS {
            return None;
        }
        let mut schedule = LegSchedule {
            points: [Breakpoint::default(); MAX_BREAKPOINTS],
            len: points.len() as u8,
        };
        schedule.points[..points.len()].copy_from_slice(points);
        Some(schedule)
    }

    /// The breakpoints, in order.
    pub fn points(&self) -> &[Breakpoint] {
        &self.points[..usize::from(self.len)]
    }

    fn voltage_at(&self, t_s: f32, interpolation: Interpolation) -> f32 {
        let points = self.points();
        let Some(first) = points.first() else {
            return 0.0;
        };
        if t_s < first.t_s {
            return first.voltage_v;
        }
        // Last breakpoint with t_j ≤ t.
        let index = points.iter().rposition(|p| p.t_s <= t_s).unwrap_or(0);
        let current = points[index];
        match (interpolation, points.get(index + 1)) {
            (Interpolation::Linear, Some(next)) => {
                current.voltage_v
                    + (next.voltage_v - current.voltage_v) * (t_s - current.t_s)
                        / (next.t_s - current.t_s)
            }
            _ => current.voltage_v,
        }
    }
}

/// How a schedule moves between breakpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Interpolation {
    /// Zero-order hold of the last breakpoint's voltage. The default.
    #[default]
    Hold,
    /// Straight line to the next breakpoint.
    Linear,
}

/// Configuration of [`OpenLoopController`]; `source` selects the shape in YAML.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "source", rename_all = "snake_case"))]
// No allocation, so no boxing: the schedule variant is a bounded ~0.4 kB.
#[allow(clippy::large_enum_variant)]
pub enum OpenLoopConfig {
    /// Constant voltage per leg (Fig. 4: 1 V lifts; Figs. 5–6: 0 V sinks).
    Constant {
        /// Voltage per leg, V.
        voltage_v: LegValues,
    },
    /// A step per leg at `time_s`.
    Step {
        /// Step time, s.
        time_s: f32,
        /// Voltage before the step, V.
        before_v: LegValues,
        /// Voltage from the step on, V.
        after_v: LegValues,
    },
    /// A piecewise schedule per leg.
    Schedule {
        /// Hold (default) or linear between breakpoints.
        #[cfg_attr(feature = "serde", serde(default))]
        interpolation: Interpolation,
        /// Six schedules, leg 1 first.
        legs: [LegSchedule; LEG_COUNT],
    },
}

impl OpenLoopConfig {
    /// Checks every value; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let check_legs = |values: &LegValues, field: &'static str| {
            values.0.iter().enumerate().try_for_each(|(leg, v)| {
                if v.is_finite() {
                    Ok(())
                } else {
                    Err(ConfigError::at(field, leg, "must be a finite voltage"))
                }
            })
        };
        match self {
            OpenLoopConfig::Constant { voltage_v } => check_legs(voltage_v, "voltage_v"),
            OpenLoopConfig::Step {
                time_s,
                before_v,
                after_v,
            } => {
                require_finite(*time_s, "time_s")?;
                check_legs(before_v, "before_v")?;
                check_legs(after_v, "after_v")
            }
            OpenLoopConfig::Schedule { legs, .. } => {
                for (leg, schedule) in legs.iter().enumerate() {
                    let points = schedule.points();
                    if points.is_empty() {
                        return Err(ConfigError::at(
                            "legs",
                            leg,
                            "needs at least one breakpoint",
                        ));
                    }
                    if points
                        .iter()
                        .any(|p| !(p.t_s.is_finite() && p.voltage_v.is_finite()))
                    {
                        return Err(ConfigError::at(
                            "legs",
                            leg,
                            "breakpoint times and voltages must be finite",
                        ));
                    }
                    if points.windows(2).any(|pair| pair[1].t_s <= pair[0].t_s) {
                        return Err(ConfigError::at(
                            "legs",
                            leg,
                            "breakpoint times must increase strictly",
                        ));
                    }
                }
                Ok(())
            }
        }
    }
}

/// Wire layout (kind 2): `source` u8 (0 constant, 1 step, 2 schedule), then
/// constant: 6 × f32 `voltage_v`; step: f32 `time_s`, 6 × f32 `before_v`, 6 × f32 `after_v`;
/// schedule: u8 `interpolation` (0 hold, 1 linear), then per leg a u8 count (≤ 8) and
/// count × (f32 `t_s`, f32 `voltage_v`). All f32 little-endian.
impl ConfigCodec for OpenLoopConfig {
    fn encode(&self, writer: &mut ConfigWriter<'_>) -> Result<(), CodecError> {
        match self {
            OpenLoopConfig::Constant { voltage_v } => {
                writer.u8(0)?;
                writer.f32x6(&voltage_v.0)
            }
            OpenLoopConfig::Step {
                time_s,
                before_v,
                after_v,
            } => {
                writer.u8(1)?;
                writer.f32(*time_s)?;
                writer.f32x6(&before_v.0)?;
                writer.f32x6(&after_v.0)
            }
            OpenLoopConfig::Schedule {
                interpolation,
                legs,
            } => {
                writer.u8(2)?;
                writer.u8(match interpolation {
                    Interpolation::Hold => 0,
                    Interpolation::Linear => 1,
                })?;
                for schedule in legs {
                    writer.u8(schedule.len)?;
                    for point in schedule.points() {
                        writer.f32(point.t_s)?;
                        writer.f32(point.voltage_v)?;
                    }
                }
                Ok(())
            }
        }
    }

    fn decode(reader: &mut ConfigReader<'_>) -> Result<Self, CodecError> {
        match reader.u8()? {
            0 => Ok(OpenLoopConfig::Constant {
                voltage_v: LegValues(reader.f32x6()?),
            }),
            1 => Ok(OpenLoopConfig::Step {
                time_s: reader.f32()?,
                before_v: LegValues(reader.f32x6()?),
                after_v: LegValues(reader.f32x6()?),
            }),
            2 => {
                let interpolation = match reader.u8()? {
                    0 => Interpolation::Hold,
                    1 => Interpolation::Linear,
                    value => {
                        return Err(CodecError::BadEnum {
                            field: "interpolation",
                            value,
                        })
                    }
                };
                let mut legs = [LegSchedule {
                    points: [Breakpoint::default(); MAX_BREAKPOINTS],
                    len: 0,
                }; LEG_COUNT];
                for schedule in legs.iter_mut() {
                    let count = reader.u8()?;
                    if usize::from(count) > MAX_BREAKPOINTS {
                        return Err(CodecError::TooMany {
                            field: "legs",
                            count,
                        });
                    }
                    schedule.len = count;
                    for point in schedule.points[..usize::from(count)].iter_mut() {
                        point.t_s = reader.f32()?;
                        point.voltage_v = reader.f32()?;
                    }
                }
                Ok(OpenLoopConfig::Schedule {
                    interpolation,
                    legs,
                })
            }
            value => Err(CodecError::BadEnum {
                field: "source",
                value,
            }),
        }
    }
}

/// Evaluates an [`OpenLoopConfig`] at each sample's time; stateless.
#[derive(Debug, Clone)]
pub struct OpenLoopController {
    config: OpenLoopConfig,
}

impl ControlLaw for OpenLoopController {
    type Config = OpenLoopConfig;

    fn new(config: &OpenLoopConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(OpenLoopController {
            config: config.clone(),
        })
    }
}

impl Controller for OpenLoopController {
    fn update(&mut self, input: &ControlInput) -> [f32; LEG_COUNT] {
        match &self.config {
            OpenLoopConfig::Constant { voltage_v } => voltage_v.0,
            OpenLoopConfig::Step {
                time_s,
                before_v,
                after_v,
            } => {
                if input.t_s < *time_s {
                    before_v.0
                } else {
                    after_v.0
                }
            }
            OpenLoopConfig::Schedule {
                interpolation,
                legs,
            } => {
                let mut out = [0.0; LEG_COUNT];
                for (value, schedule) in out.iter_mut().zip(legs.iter()) {
                    *value = schedule.voltage_at(input.t_s, *interpolation);
                }
                out
            }
        }
    }

    fn reset(&mut self) {}
}

#[cfg(feature = "serde")]
mod serde_impls {
    //! YAML shapes that need more than a derive: a number or six numbers for [`LegValues`], a
    //! bounded list for [`LegSchedule`].
    use super::{Breakpoint, LegSchedule, LegValues, LEG_COUNT, MAX_BREAKPOINTS};
    use core::fmt;
    use serde::de::{self, SeqAccess, Visitor};
    use serde::ser::SerializeSeq;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    impl Serialize for LegValues {
        fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
            self.0.serialize(serializer)
        }
    }

    struct LegValuesVisitor;

    impl<'de> Visitor<'de> for LegValuesVisitor {
        type Value = LegValues;

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a voltage for all legs or a list of six voltages")
        }

        fn visit_f64<E: de::Error>(self, v: f64) -> Result<LegValues, E> {
            Ok(LegValues([v as f32; LEG_COUNT]))
        }

        fn visit_i64<E: de::Error>(self, v: i64) -> Result<LegValues, E> {
            Ok(LegValues([v as f32; LEG_COUNT]))
        }

        fn visit_u64<E: de::Error>(self, v: u64) -> Result<LegValues, E> {
            Ok(LegValues([v as f32; LEG_COUNT]))
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<LegValues, A::Error> {
            let mut values = [0.0f32; LEG_COUNT];
            for (index, value) in values.iter_mut().enumerate() {
                *value = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(index, &self))?;
            }
            if seq.next_element::<f32>()?.is_some() {
                return Err(de::Error::invalid_length(LEG_COUNT + 1, &self));
            }
            Ok(LegValues(values))
        }
    }

    impl<'de> Deserialize<'de> for LegValues {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            deserializer.deserialize_any(LegValuesVisitor)
        }
    }

    impl Serialize for LegSchedule {
        fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
            let mut seq = serializer.serialize_seq(Some(self.points().len()))?;
            for point in self.points() {
                seq.serialize_element(point)?;
            }
            seq.end()
        }
    }

    struct LegScheduleVisitor;

    impl<'de> Visitor<'de> for LegScheduleVisitor {
        type Value = LegSchedule;

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(
                f,
                "a list of at most {MAX_BREAKPOINTS} breakpoints {{t_s, voltage_v}}"
            )
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<LegSchedule, A::Error> {
            let mut points = [Breakpoint::default(); MAX_BREAKPOINTS];
            let mut len = 0;
            while let Some(point) = seq.next_element::<Breakpoint>()? {
                if len == MAX_BREAKPOINTS {
                    return Err(de::Error::invalid_length(len + 1, &self));
                }
                points[len] = point;
                len += 1;
            }
            LegSchedule::new(&points[..len]).ok_or_else(|| de::Error::invalid_length(len, &self))
        }
    }

    impl<'de> Deserialize<'de> for LegSchedule {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            deserializer.deserialize_seq(LegScheduleVisitor)
        }
    }
}
