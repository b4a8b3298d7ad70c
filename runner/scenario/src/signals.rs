//! The recorded signals: one fixed-size row of `f64` per controller sample, addressed by name.
//!
//! Names are `group.component`, e.g. `pose.z`, `leg_length.3`, `energy.electrical_in`. Legs are
//! numbered 1–6 as in the paper. The same table names the fields of the `/telemetry` MCAP
//! message (with `.` replaced by `_`), so bounds, telemetry and summary never disagree.

use std::fmt;

/// Components of a pose-shaped group, in `Pose = [x, y, z, roll, pitch, yaw]` order.
pub const POSE_AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
/// Components of a leg-shaped group (1-based leg numbers).
pub const LEG_NUMBERS: [&str; 6] = ["1", "2", "3", "4", "5", "6"];
/// Components of the energy ledger.
pub const ENERGY_TERMS: [&str; 6] = [
    "kinetic",
    "potential",
    "magnetic",
    "electrical_in",
    "copper_loss",
    "friction_loss",
];
/// Components of the controller-timing group: wall-clock period between samples, lateness
/// against the real-time schedule, round-trip latency and the controller's compute time (s),
/// then the link's cumulative retransmission, real-time miss and late-command counts, and the
/// real-time backlog: bytes of samples sent whose command had not arrived by the sample's
/// deadline (all 0 for `sim`).
pub const TIMING_TERMS: [&str; 8] = [
    "period",
    "jitter",
    "latency",
    "compute",
    "retransmissions",
    "misses",
    "late_commands",
    "backlog_bytes",
];

/// A group of related signals sharing a prefix and a unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalGroup {
    Time,
    Pose,
    PoseRate,
    Reference,
    Error,
    LegLength,
    LegRate,
    ReferenceLeg,
    LegError,
    MeasuredLeg,
    Current,
    Voltage,
    Force,
    Energy,
    Timing,
    /// The voltage the driver applied over the plant step before the sample (PWM grid, current
    /// limit), V; the commanded one is `voltage`.
    DriverVoltage,
    /// 1 where the driver's current limit held the leg's current in that plant step, else 0.
    DriverLimiting,
}

impl SignalGroup {
    /// Every group in row order.
    pub const ALL: [SignalGroup; 17] = [
        SignalGroup::Time,
        SignalGroup::Pose,
        SignalGroup::PoseRate,
        SignalGroup::Reference,
        SignalGroup::Error,
        SignalGroup::LegLength,
        SignalGroup::LegRate,
        SignalGroup::ReferenceLeg,
        SignalGroup::LegError,
        SignalGroup::MeasuredLeg,
        SignalGroup::Current,
        SignalGroup::Voltage,
        SignalGroup::Force,
        SignalGroup::Energy,
        SignalGroup::Timing,
        SignalGroup::DriverVoltage,
        SignalGroup::DriverLimiting,
    ];

    pub fn prefix(self) -> &'static str {
        match self {
            SignalGroup::Time => "t",
            SignalGroup::Pose => "pose",
            SignalGroup::PoseRate => "pose_rate",
            SignalGroup::Reference => "reference",
            SignalGroup::Error => "error",
            SignalGroup::LegLength => "leg_length",
            SignalGroup::LegRate => "leg_rate",
            SignalGroup::ReferenceLeg => "reference_leg",
            SignalGroup::LegError => "leg_error",
            SignalGroup::MeasuredLeg => "measured_leg",
            SignalGroup::Current => "current",
            SignalGroup::Voltage => "voltage",
            SignalGroup::Force => "force",
            SignalGroup::Energy => "energy",
            SignalGroup::Timing => "timing",
            SignalGroup::DriverVoltage => "driver_voltage",
            SignalGroup::DriverLimiting => "driver_limiting",
        }
    }

    pub fn components(self) -> &'static [&'static str] {
        match self {
            SignalGroup::Time => &[],
            SignalGroup::Pose
            | SignalGroup::PoseRate
            | SignalGroup::Reference
            | SignalGroup::Error => &POSE_AXES,
            SignalGroup::LegLength
            | SignalGroup::LegRate
            | SignalGroup::ReferenceLeg
            | SignalGroup::LegError
            | SignalGroup::MeasuredLeg
            | SignalGroup::Current
            | SignalGroup::Voltage
            | SignalGroup::Force
            | SignalGroup::DriverVoltage
            | SignalGroup::DriverLimiting => &LEG_NUMBERS,
            SignalGroup::Energy => &ENERGY_TERMS,
            SignalGroup::Timing => &TIMING_TERMS,
        }
    }

    /// Number of columns this group occupies in a row.
    pub fn width(self) -> usize {
        self.components().len().max(1)
    }

    /// Column of the group's first component.
    pub fn offset(self) -> usize {
        SignalGroup::ALL
            .iter()
            .take_while(|g| **g != self)
            .map(|g| g.width())
            .sum()
    }

    /// Unit of the group's components; `axis` selects m vs rad for pose-shaped groups.
    pub fn unit(self, component: usize) -> &'static str {
        let angular = component >= 3;
        match self {
            SignalGroup::Time => "s",
            SignalGroup::Pose | SignalGroup::Reference | SignalGroup::Error => {
                if angular {
                    "rad"
                } else {
                    "m"
                }
            }
            SignalGroup::PoseRate => {
                if angular {
                    "rad/s"
                } else {
                    "m/s"
                }
            }
            SignalGroup::LegLength
            | SignalGroup::ReferenceLeg
            | SignalGroup::LegError
            | SignalGroup::MeasuredLeg => "m",
            SignalGroup::LegRate => "m/s",
            SignalGroup::Current => "A",
            SignalGroup::Voltage | SignalGroup::DriverVoltage => "V",
            SignalGroup::DriverLimiting => "1",
            SignalGroup::Force => "N",
            SignalGroup::Energy => "J",
            SignalGroup::Timing => match component {
                0..=3 => "s",
                4..=6 => "count",
                _ => "byte",
            },
        }
    }
}

/// Total number of columns in a sample row.
pub const SIGNAL_COUNT: usize = 1 + 6 * 12 + 6 + TIMING_TERMS.len() + 6 * 2;

/// One recorded sample: every signal at one controller instant.
pub type SampleRow = [f64; SIGNAL_COUNT];

/// A single signal: a column of the sample row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SignalId {
    pub group: SignalGroup,
    /// Index into `group.components()` (0 for `t`).
    pub component: usize,
}

impl SignalId {
    pub fn new(group: SignalGroup, component: usize) -> Self {
        SignalId { group, component }
    }

    pub fn column(self) -> usize {
        self.group.offset() + self.component
    }

    pub fn unit(self) -> &'static str {
        self.group.unit(self.component)
    }

    /// Every signal in row order.
    pub fn all() -> impl Iterator<Item = SignalId> {
        SignalGroup::ALL
            .into_iter()
            .flat_map(|g| (0..g.width()).map(move |c| SignalId::new(g, c)))
    }

    /// Every signal of `group`.
    pub fn of_group(group: SignalGroup) -> impl Iterator<Item = SignalId> {
        (0..group.width()).map(move |c| SignalId::new(group, c))
    }

    /// Parses `group.component` (or `t`). `group.*` is a pattern for every component of a
    /// group; see [`parse_signal_pattern`].
    pub fn parse(name: &str) -> Option<SignalId> {
        SignalId::all().find(|s| s.to_string() == name)
    }
}

impl fmt::Display for SignalId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.group.components().get(self.component) {
            Some(c) => write!(f, "{}.{}", self.group.prefix(), c),
            None => f.write_str(self.group.prefix()),
        }
    }
}

/// A signal name or pattern that names no signal; its message lists the valid names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown signal `{pattern}`; valid signals are {}",
    valid_signal_summary()
)]
pub struct UnknownSignal {
    pub pattern: String,
}

/// Parses a signal name or a `group.*` pattern into the signals it names.
pub fn parse_signal_pattern(pattern: &str) -> Result<Vec<SignalId>, UnknownSignal> {
    if let Some(prefix) = pattern.strip_suffix(".*") {
        if let Some(group) = SignalGroup::ALL
            .into_iter()
            .find(|g| g.prefix() == prefix && !g.components().is_empty())
        {
            return Ok((0..group.width())
                .map(|c| SignalId::new(group, c))
                .collect());
        }
    } else if let Some(id) = SignalId::parse(pattern) {
        return Ok(vec![id]);
    }
    Err(UnknownSignal {
        pattern: pattern.to_string(),
    })
}

/// A compact list of every valid signal name, e.g. `t, pose.{x,y,z,roll,pitch,yaw}, ...`,
/// with `group.*` meaning all components of a group.
pub fn valid_signal_summary() -> String {
    let groups: Vec<String> = SignalGroup::ALL
        .iter()
        .map(|g| {
            if g.components().is_empty() {
                g.prefix().to_string()
            } else {
                format!("{}.{{{}}}", g.prefix(), g.components().join(","))
            }
        })
        .collect();
    format!("{} (or `group.*` for all of a group)", groups.join(", "))
}

/// The name of a signal's field in the `/telemetry` message: the signal name with `.` → `_`.
pub fn telemetry_field_name(id: SignalId) -> String {
    id.to_string().replace('.', "_")
}

/// Recorded samples of one run (a recording read back for the report), in time order, stored
/// by column so that a figure reads one contiguous array per signal. A trace keeps only the
/// signals its readers state ([`Trace::keeping`]): reading another one is a bug in the runner
/// and panics (the run's report share becomes a note with the message), it never reads as data.
///
/// The kept columns share one allocation, `capacity` values each, so that a long run's trace
/// is one large block of memory (which the kernel can back with huge pages).
#[derive(Debug, Clone)]
pub struct Trace {
    values: Vec<f64>,
    capacity: usize,
    len: usize,
    /// The columns kept, ascending (always `t`); column `kept[i]` is slot `i` of `values`.
    kept: Vec<usize>,
}

impl Default for Trace {
    fn default() -> Self {
        Trace::with_capacity(0)
    }
}

impl Trace {
    /// An empty trace of every signal with room for `samples` rows.
    pub fn with_capacity(samples: usize) -> Self {
        Trace::keeping(samples, SignalId::all())
    }

    /// An empty trace of `t` and `signals` only, with room for `samples` rows.
    pub fn keeping(samples: usize, signals: impl IntoIterator<Item = SignalId>) -> Self {
        let mut kept: Vec<usize> = std::iter::once(0)
            .chain(signals.into_iter().map(SignalId::column))
            .collect();
        kept.sort_unstable();
        kept.dedup();
        let mut trace = Trace {
            values: Vec::new(),
            capacity: 0,
            len: 0,
            kept,
        };
        trace.reserve(samples);
        trace
    }

    /// Room for `samples` rows in all.
    fn reserve(&mut self, samples: usize) {
        if samples <= self.capacity {
            return;
        }
        let mut values = vec![0.0; samples * self.kept.len()];
        advise_huge_pages(&mut values);
        for slot in 0..self.kept.len() {
            values[slot * samples..][..self.len].copy_from_slice(self.slot_values(slot));
        }
        self.values = values;
        self.capacity = samples;
    }

    fn slot_values(&self, slot: usize) -> &[f64] {
        &self.values[slot * self.capacity..][..self.len]
    }

    /// Appends one sample (its kept signals).
    pub fn push(&mut self, row: &SampleRow) {
        if self.len == self.capacity {
            self.reserve((2 * self.capacity).max(64));
        }
        for (slot, &c) in self.kept.iter().enumerate() {
            self.values[slot * self.capacity + self.len] = row[c];
        }
        self.len += 1;
    }

    fn stored(&self, id: SignalId) -> &[f64] {
        let c = id.column();
        let Ok(slot) = self.kept.binary_search(&c) else {
            panic!(
                "signal {id} was not kept in this run's trace (runner bug: add it where the run \
                 chooses its signals)"
            );
        };
        self.slot_values(slot)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The values of one signal over the whole run.
    pub fn column(&self, id: SignalId) -> impl Iterator<Item = f64> + '_ {
        self.stored(id).iter().copied()
    }

    /// `(t_s, value)` pairs of one signal.
    pub fn series(&self, id: SignalId) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.slot_values(0)
            .iter()
            .copied()
            .zip(self.stored(id).iter().copied())
    }
}

/// Asks the kernel to back a large block with transparent huge pages (Linux `madvise`; a
/// hint, ignored where unsupported): filling a 32 MB trace then takes 16 page faults instead
/// of 8 000.
fn advise_huge_pages(values: &mut [f64]) {
    #[cfg(target_os = "linux")]
    {
        const HUGE_PAGE_BYTES: usize = 2 << 20;
        let start = values.as_mut_ptr() as usize;
        let end = start + std::mem::size_of_val(values);
        let aligned_start = start.next_multiple_of(HUGE_PAGE_BYTES);
        let aligned_end = end / HUGE_PAGE_BYTES * HUGE_PAGE_BYTES;
        if aligned_end > aligned_start {
            // SAFETY: the range lies inside `values`, which this function borrows mutably;
            // MADV_HUGEPAGE changes how the pages are backed, never their contents.
            unsafe {
                libc::madvise(
                    aligned_start as *mut libc::c_void,
                    aligned_end - aligned_start,
                    libc::MADV_HUGEPAGE,
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_cover_the_row_exactly_once() {
        let columns: Vec<usize> = SignalId::all().map(|s| s.column()).collect();
        assert_eq!(columns, (0..SIGNAL_COUNT).collect::<Vec<_>>());
    }

    #[test]
    fn names_round_trip() {
        for id in SignalId::all() {
            assert_eq!(SignalId::parse(&id.to_string()), Some(id));
        }
        assert_eq!(
            SignalId::parse("leg_length.3"),
            Some(SignalId::new(SignalGroup::LegLength, 2))
        );
        assert_eq!(SignalId::parse("pose.q"), None);
    }

    #[test]
    fn patterns_expand_and_unknown_names_list_valid_ones() {
        assert_eq!(parse_signal_pattern("voltage.*").unwrap().len(), 6);
        let err = parse_signal_pattern("pose.q").unwrap_err().to_string();
        assert!(err.contains("pose.{x,y,z,roll,pitch,yaw}"), "{err}");
        assert!(parse_signal_pattern("t.*").is_err());
    }
}
