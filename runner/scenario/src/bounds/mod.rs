//! Pass/fail criteria of a run (simulation time only), judged sample by sample as the run goes.
//!
//! Each family of bounds owns, in its own file, its kinds as written in a scenario (a serde
//! enum), their resolution (checked values, expanded signal patterns), their online check and,
//! for the tests, a trace-based oracle and examples: extremes and final values, RMS, step
//! response, monotonic, hardware limits (the [`families!`] call below). A family implements
//! [`Family`]; its file is the module the list declares. A new kind of a family touches only
//! that file and the table of scenarios/README.md, which a test keeps equal to the kinds
//! accepted; a new family is a new file and one entry in the list.
//!
//! [`Bound::check`] starts a [`BoundCheck`], which keeps running figures (extremes, sums, the
//! step's start, a settling streak), never the run's samples — except a rise or settling time
//! whose target is the signal's own final value (no reference, no `target`), which keeps that
//! signal from `start_s` until the end. Every outcome carries the actual value, the
//! expectation and a one-line message that states both.

#[cfg(any(test, feature = "trace-oracle"))]
mod oracle;

use crate::error::InputError;
use crate::format::sig4;
use crate::signals::{parse_signal_pattern, SampleRow, SignalGroup, SignalId};
use serde::de::{
    self, DeserializeOwned, DeserializeSeed, EnumAccess, IntoDeserializer, VariantAccess, Visitor,
};
use serde::{Deserialize, Deserializer, Serialize};
use serde_saphyr::Spanned;
use std::fmt;
use std::path::Path;
use std::sync::LazyLock;

/// Time window `[from_s, to_s]`, inclusive; `None` ends are open.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Window {
    pub from_s: Option<f64>,
    pub to_s: Option<f64>,
}

impl Window {
    fn contains(&self, t_s: f64) -> bool {
        self.from_s.is_none_or(|from| t_s >= from - 1e-12)
            && self.to_s.is_none_or(|to| t_s <= to + 1e-12)
    }

    fn describe(&self) -> String {
        match (self.from_s, self.to_s) {
            (None, None) => String::new(),
            (from, to) => format!(
                " in [{}, {}] s",
                sig4(from.unwrap_or(0.0)),
                to.map_or("end".to_string(), sig4)
            ),
        }
    }
}

/// Facts about the plant that some bounds compare against.
#[derive(Debug, Clone)]
pub struct BoundContext {
    pub stroke_min_m: f64,
    pub stroke_max_m: f64,
    pub supply_v: f64,
    /// `Some(description)` when the run stopped because the integrator diverged.
    pub divergence: Option<String>,
}

/// The verdict of one bound, as written to `summary.json` and `junit.xml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundOutcome {
    pub name: String,
    /// The measured value (`null` when it could not be measured, e.g. never settled).
    pub actual: Option<f64>,
    pub expected: String,
    pub pass: bool,
    pub message: String,
}

/// The reference at a completed run's last sample, known before the run starts: that sample is
/// at t = periods × period, so its reference pose and leg lengths (eq. 7) are the same
/// `pose_at` and `inverse_kinematics` calls made in advance. A step without a `target` aims
/// at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinalReference {
    pub pose: [f64; 6],
    pub leg_m: [f64; 6],
}

impl FinalReference {
    /// The final value of a reference signal (`reference.*`, `reference_leg.*`).
    fn value(&self, signal: SignalId) -> Option<f64> {
        match signal.group {
            SignalGroup::Reference => Some(self.pose[signal.component]),
            SignalGroup::ReferenceLeg => Some(self.leg_m[signal.component]),
            _ => None,
        }
    }

    /// Whether `row` carries exactly (bit for bit) this reference.
    pub fn is_in(&self, row: &SampleRow) -> bool {
        SignalId::of_group(SignalGroup::Reference)
            .chain(SignalId::of_group(SignalGroup::ReferenceLeg))
            .all(|id| self.value(id).map(f64::to_bits) == Some(row[id.column()].to_bits()))
    }
}

/// One family of bounds: its kinds as written (`Spec`: a serde enum named `BoundSpec` whose
/// variants are the kinds, so that the YAML errors read `struct variant BoundSpec::Max`),
/// resolved (`Self`) and being judged (`Check`).
trait Family: Sized + Clone + fmt::Debug + PartialEq + Into<Bound> {
    type Spec: DeserializeOwned + fmt::Debug;
    type Check: Clone + fmt::Debug;

    /// The bounds a spec stands for (one per signal of its pattern), or what is wrong with it.
    fn resolve(spec: &Self::Spec, at: &SpecAt) -> Result<Vec<Self>, InputError>;

    /// A short, stable name such as `final pose.z` or `settling_time error.z`.
    fn name(&self) -> String;

    /// Starts judging the bound on a run whose reference ends at `final_reference`.
    fn check(&self, final_reference: &FinalReference) -> Self::Check;

    /// Takes the run's next sample row.
    fn push(check: &mut Self::Check, row: &SampleRow);

    /// The verdict on a completed run whose last row is `last_row`.
    fn finish(
        &self,
        check: Self::Check,
        last_row: &SampleRow,
        context: &BoundContext,
    ) -> BoundOutcome;

    /// The verdict given by how the run ended alone, for a bound about that (`no_divergence`);
    /// every other bound is "not evaluated" on a diverged run.
    fn verdict_on_ending(&self, _context: &BoundContext) -> Option<BoundOutcome> {
        None
    }

    /// Test oracle: the verdict on a completed run's whole trace, computed from the trace.
    #[cfg(any(test, feature = "trace-oracle"))]
    fn on_trace(&self, trace: &crate::signals::Trace, context: &BoundContext) -> BoundOutcome;

    /// Test cases of every kind, judged on the synthetic run of `judge`'s tests (a z step at
    /// 0.1 s, a roll step at 0.2 s) both online and by [`Family::on_trace`].
    #[cfg(any(test, feature = "trace-oracle"))]
    fn examples() -> Vec<Self>;
}

/// Declares the families, each the module of its file: the resolved [`Bound`], the written
/// [`BoundSpec`] and the running [`BoundCheck`] each hold one family's type, and dispatch to it.
macro_rules! families {
    ($($family:ident :: $variant:ident),* $(,)?) => {
        $(pub mod $family;)*

        /// A resolved bound on one signal (patterns are expanded when the scenario is resolved).
        #[derive(Debug, Clone, PartialEq)]
        pub enum Bound {
            $($variant($family::Bound),)*
        }

        $(impl From<$family::Bound> for Bound {
            fn from(bound: $family::Bound) -> Bound {
                Bound::$variant(bound)
            }
        })*

        /// One item of a scenario's `bounds:` list: one kind of one family.
        #[derive(Debug)]
        pub enum BoundSpec {
            $($variant($family::BoundSpec),)*
        }

        /// What a bound keeps of the samples so far.
        #[derive(Debug, Clone)]
        enum Figures {
            $($variant($family::Check),)*
        }

        /// Every kind of bound, in the families' order.
        static KINDS: LazyLock<Vec<&'static str>> = LazyLock::new(|| {
            [$(variants_of::<<$family::Bound as Family>::Spec>(),)*].concat()
        });

        /// Reads the rest of a bound of kind `kind` (one of [`KINDS`]).
        fn spec_of_kind<'de, V: VariantAccess<'de>>(
            kind: &'static str,
            variant: V,
        ) -> Result<BoundSpec, V::Error> {
            $(if variants_of::<<$family::Bound as Family>::Spec>().contains(&kind) {
                return Deserialize::deserialize(KnownKind { kind, variant }).map(BoundSpec::$variant);
            })*
            unreachable!("`{kind}` is one of the kinds of bound")
        }

        impl BoundSpec {
            fn resolve(&self, at: &SpecAt) -> Result<Vec<Bound>, InputError> {
                match self {
                    $(BoundSpec::$variant(spec) => Ok($family::Bound::resolve(spec, at)?
                        .into_iter()
                        .map(Bound::$variant)
                        .collect()),)*
                }
            }
        }

        impl Bound {
            /// A short, stable name such as `final pose.z` or `settling_time error.z`.
            pub fn name(&self) -> String {
                match self {
                    $(Bound::$variant(bound) => bound.name(),)*
                }
            }

            /// Starts judging the bound on a run whose reference ends at `final_reference`.
            pub fn check(&self, final_reference: &FinalReference) -> BoundCheck {
                let figures = match self {
                    $(Bound::$variant(bound) => Figures::$variant(bound.check(final_reference)),)*
                };
                BoundCheck {
                    bound: self.clone(),
                    figures,
                }
            }

            fn verdict_on_ending(&self, context: &BoundContext) -> Option<BoundOutcome> {
                match self {
                    $(Bound::$variant(bound) => bound.verdict_on_ending(context),)*
                }
            }

            #[cfg(any(test, feature = "trace-oracle"))]
            fn completed_on_trace(
                &self,
                trace: &crate::signals::Trace,
                context: &BoundContext,
            ) -> BoundOutcome {
                match self {
                    $(Bound::$variant(bound) => bound.on_trace(trace, context),)*
                }
            }

            /// Bounds of every kind (see [`Family::examples`]).
            #[cfg(any(test, feature = "trace-oracle"))]
            pub fn examples() -> Vec<Bound> {
                let mut bounds = Vec::new();
                $(bounds.extend($family::Bound::examples().into_iter().map(Bound::$variant));)*
                bounds
            }
        }

        impl BoundCheck {
            /// Takes the run's next sample row.
            pub fn push(&mut self, row: &SampleRow) {
                match &mut self.figures {
                    $(Figures::$variant(check) => $family::Bound::push(check, row),)*
                }
            }

            fn completed(self, last_row: &SampleRow, context: &BoundContext) -> BoundOutcome {
                match (self.bound, self.figures) {
                    $((Bound::$variant(bound), Figures::$variant(check)) => {
                        bound.finish(check, last_row, context)
                    })*
                    (bound, figures) => unreachable!("{bound:?} is never judged with {figures:?}"),
                }
            }
        }
    };
}

families!(
    extremes::Extremes,
    rms::Rms,
    step::Step,
    monotonic::Monotonic,
    hardware::Hardware,
);

/// The resolved bounds of a scenario's `bounds:` list in `file`: `no_divergence` first (always
/// checked, listing it is optional), then the others in their order, patterns expanded.
pub fn resolve(specs: &[Spanned<BoundSpec>], file: &Path) -> Result<Vec<Bound>, InputError> {
    let no_divergence = Bound::Hardware(hardware::Bound::NoDivergence);
    let mut bounds = vec![no_divergence.clone()];
    for spec in specs {
        let at = SpecAt {
            file,
            line: spec.referenced.line(),
            column: spec.referenced.column(),
        };
        for bound in spec.value.resolve(&at)? {
            if bound != no_divergence {
                bounds.push(bound);
            }
        }
    }
    Ok(bounds)
}

/// Where a bound is written: its resolution errors name this file, line and column.
struct SpecAt<'a> {
    file: &'a Path,
    line: u64,
    column: u64,
}

impl SpecAt<'_> {
    fn error(&self, message: impl Into<String>) -> InputError {
        InputError::new(self.file, message).at(self.line, self.column)
    }

    /// Every given value of `values` (key, value) is finite.
    fn finite(&self, values: &[(&str, Option<f64>)]) -> Result<(), InputError> {
        for (key, v) in values {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(self
                        .error(format!("bound `{key}` is {v}, not a finite number"))
                        .help(format!("give `{key}` a finite number")));
                }
            }
        }
        Ok(())
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<(), InputError> {
        if v < 0.0 {
            Err(self
                .error(format!("bound `{key}` must not be negative, got {v}"))
                .help(format!("give `{key}` a value ≥ 0")))
        } else {
            Ok(())
        }
    }

    fn window(&self, from_s: Option<f64>, to_s: Option<f64>) -> Result<Window, InputError> {
        self.finite(&[("from_s", from_s), ("to_s", to_s)])?;
        if let (Some(a), Some(b)) = (from_s, to_s) {
            if b < a {
                return Err(self
                    .error(format!(
                        "window ends (to_s = {b}) before it starts (from_s = {a})"
                    ))
                    .help("make to_s ≥ from_s"));
            }
        }
        Ok(Window { from_s, to_s })
    }

    /// One bound per signal of `pattern` (a name or `group.*`).
    fn each<B>(&self, pattern: &str, build: impl Fn(SignalId) -> B) -> Result<Vec<B>, InputError> {
        let signals = parse_signal_pattern(pattern).map_err(|unknown| {
            self.error(unknown.to_string())
                .help("use one of the signal names listed")
        })?;
        Ok(signals.into_iter().map(build).collect())
    }
}

impl<'de> Deserialize<'de> for BoundSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<BoundSpec, D::Error> {
        deserializer.deserialize_enum("BoundSpec", &KINDS, SpecVisitor)
    }
}

/// Reads a bound as the derived enum of all kinds did: the kind, then its family's fields.
struct SpecVisitor;

impl<'de> Visitor<'de> for SpecVisitor {
    type Value = BoundSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("enum BoundSpec")
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<BoundSpec, A::Error> {
        let (kind, variant) = data.variant_seed(KindSeed)?;
        spec_of_kind(kind, variant)
    }
}

/// The kind of a bound, one of [`KINDS`].
struct KindSeed;

impl<'de> DeserializeSeed<'de> for KindSeed {
    type Value = &'static str;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<&'static str, D::Error> {
        deserializer.deserialize_identifier(self)
    }
}

impl Visitor<'_> for KindSeed {
    type Value = &'static str;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("variant identifier")
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<&'static str, E> {
        let index = usize::try_from(v).ok();
        index.and_then(|i| KINDS.get(i).copied()).ok_or_else(|| {
            E::invalid_value(
                de::Unexpected::Unsigned(v),
                &format!("variant index 0 <= i < {}", KINDS.len()).as_str(),
            )
        })
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<&'static str, E> {
        KINDS
            .iter()
            .find(|kind| **kind == v)
            .copied()
            .ok_or_else(|| E::unknown_variant(v, &KINDS))
    }

    fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<&'static str, E> {
        self.visit_str(&String::from_utf8_lossy(v))
    }
}

/// A bound whose kind has been read: hands its family's derived enum that kind again and the
/// rest of the YAML as it is.
struct KnownKind<A> {
    kind: &'static str,
    variant: A,
}

impl<'de, A: VariantAccess<'de>> Deserializer<'de> for KnownKind<A> {
    type Error = A::Error;

    fn deserialize_any<W: Visitor<'de>>(self, visitor: W) -> Result<W::Value, A::Error> {
        visitor.visit_enum(self)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct enum
        identifier ignored_any
    }
}

impl<'de, A: VariantAccess<'de>> EnumAccess<'de> for KnownKind<A> {
    type Error = A::Error;
    type Variant = A;

    fn variant_seed<S: DeserializeSeed<'de>>(self, seed: S) -> Result<(S::Value, A), A::Error> {
        let kind = seed.deserialize(self.kind.into_deserializer())?;
        Ok((kind, self.variant))
    }
}

/// The variant names of the derived enum `T` (a family's kinds), as serde lists them.
fn variants_of<T: DeserializeOwned>() -> &'static [&'static str] {
    match T::deserialize(VariantsProbe) {
        Err(Probed(Some(variants))) => variants,
        _ => unreachable!("a family's spec is a derived enum"),
    }
}

/// A deserializer that only learns the variants of the enum asked for.
struct VariantsProbe;

#[derive(Debug)]
struct Probed(Option<&'static [&'static str]>);

impl fmt::Display for Probed {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("not an enum")
    }
}

impl std::error::Error for Probed {}

impl de::Error for Probed {
    fn custom<T: fmt::Display>(_: T) -> Probed {
        Probed(None)
    }
}

impl<'de> Deserializer<'de> for VariantsProbe {
    type Error = Probed;

    fn deserialize_any<W: Visitor<'de>>(self, _: W) -> Result<W::Value, Probed> {
        Err(Probed(None))
    }

    fn deserialize_enum<W: Visitor<'de>>(
        self,
        _: &'static str,
        variants: &'static [&'static str],
        _: W,
    ) -> Result<W::Value, Probed> {
        Err(Probed(Some(variants)))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct
        identifier ignored_any
    }
}

/// One bound being judged: fed every sample row of the run in time order ([`BoundCheck::push`]),
/// then [`BoundCheck::finish`]ed with the last row.
#[derive(Debug, Clone)]
pub struct BoundCheck {
    bound: Bound,
    figures: Figures,
}

impl BoundCheck {
    /// The verdict, given the run's last row (`None`: no samples) and how it ended.
    pub fn finish(self, last_row: Option<&SampleRow>, context: &BoundContext) -> BoundOutcome {
        if let Some(verdict) = self.bound.verdict_on_ending(context) {
            return verdict;
        }
        if context.divergence.is_some() {
            return not_evaluated(self.bound.name(), last_row.map_or(0.0, |row| row[0]));
        }
        match last_row {
            None => no_samples(self.bound.name()),
            Some(last_row) => self.completed(last_row, context),
        }
    }
}

/// The outcome of a bound on a run that diverged at `stopped_s`.
fn not_evaluated(name: String, stopped_s: f64) -> BoundOutcome {
    outcome(
        name.clone(),
        None,
        "a completed run",
        false,
        format!(
            "{name} not evaluated: the run stopped at t = {} s when the plant diverged (see no_divergence)",
            sig4(stopped_s)
        ),
    )
}

fn no_samples(name: String) -> BoundOutcome {
    outcome(name, None, "samples", false, "no samples recorded".into())
}

fn outcome(
    name: String,
    actual: Option<f64>,
    expected: &str,
    pass: bool,
    message: String,
) -> BoundOutcome {
    BoundOutcome {
        name,
        actual,
        expected: expected.to_string(),
        pass,
        message,
    }
}

fn empty_window(name: String, expected: String, window: Window) -> BoundOutcome {
    let message = format!(
        "{name}: no samples{}, expected {expected}",
        window.describe()
    );
    outcome(name, None, &expected, false, message)
}

#[cfg(any(test, feature = "trace-oracle"))]
impl Bound {
    /// Test oracle: the verdict of the bound on the whole trace, as the runner gave it before
    /// judging online.
    pub fn on_trace(&self, trace: &crate::signals::Trace, context: &BoundContext) -> BoundOutcome {
        if let Some(verdict) = self.verdict_on_ending(context) {
            return verdict;
        }
        if context.divergence.is_some() {
            let time = SignalId::new(SignalGroup::Time, 0);
            return not_evaluated(self.name(), trace.column(time).last().unwrap_or(0.0));
        }
        if trace.is_empty() {
            return no_samples(self.name());
        }
        self.completed_on_trace(trace, context)
    }
}

#[cfg(test)]
impl Bound {
    /// The verdict on a completed run of these rows, judged online.
    fn judged(&self, rows: &[SampleRow], context: &BoundContext) -> BoundOutcome {
        let last = rows.last();
        let final_reference = FinalReference {
            pose: last.map_or([0.0; 6], |r| {
                std::array::from_fn(|i| r[SignalGroup::Reference.offset() + i])
            }),
            leg_m: last.map_or([0.0; 6], |r| {
                std::array::from_fn(|i| r[SignalGroup::ReferenceLeg.offset() + i])
            }),
        };
        let mut check = self.check(&final_reference);
        rows.iter().for_each(|row| check.push(row));
        check.finish(last, context)
    }
}

#[cfg(test)]
mod tests {
    use super::extremes::Bound as Extreme;
    use super::hardware::Bound as Hardware;
    use super::monotonic::Bound as Monotonic;
    use super::monotonic::Direction;
    use super::rms::Bound as Rms;
    use super::step::{Bound as Step, SettlingBand};
    use super::*;
    use crate::signals::SIGNAL_COUNT;

    const Z: SignalId = SignalId {
        group: SignalGroup::Pose,
        component: 2,
    };

    /// A first-order step response z(t) = 1 − e^(−t/τ) sampled every 1 ms, reference 1.
    fn first_order(tau_s: f64) -> Vec<SampleRow> {
        let mut trace = Vec::new();
        for k in 0..=5000 {
            let t = k as f64 * 1e-3;
            let mut row = [0.0; SIGNAL_COUNT];
            row[0] = t;
            row[Z.column()] = 1.0 - (-t / tau_s).exp();
            row[SignalId::new(SignalGroup::Reference, 2).column()] = 1.0;
            trace.push(row);
        }
        trace
    }

    fn context() -> BoundContext {
        BoundContext {
            stroke_min_m: 0.0,
            stroke_max_m: 1.0,
            supply_v: 12.0,
            divergence: None,
        }
    }

    /// The kinds of the table in scenarios/README.md (`  - kind: {...}` lines of the YAML
    /// block under `## \`bounds\``), in their order, each once.
    fn documented_kinds() -> Vec<String> {
        let readme = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/README.md");
        let text = std::fs::read_to_string(&readme).expect("scenarios/README.md is readable");
        let section = text.split("## `bounds`").nth(1).expect("a bounds section");
        let table = section.split("```").nth(1).expect("a YAML block in it");
        let mut kinds: Vec<String> = Vec::new();
        for line in table.lines() {
            if let Some((kind, _)) = line
                .trim_start()
                .strip_prefix("- ")
                .and_then(|l| l.split_once(':'))
            {
                if kinds.last().map(String::as_str) != Some(kind) {
                    kinds.push(kind.to_string());
                }
            }
        }
        kinds
    }

    /// A scenario's unknown kind is answered with this list, so the families keep the order
    /// of the documentation, and every kind is documented.
    #[test]
    fn the_kinds_are_the_documented_ones_in_their_order() {
        assert_eq!(*KINDS, documented_kinds());
    }

    #[test]
    fn first_order_step_metrics_match_closed_form() {
        let tau = 0.2;
        let trace = first_order(tau);
        // 10–90 % rise time of a first-order lag: τ ln 9.
        let rise = Bound::from(Step::RiseTime {
            signal: Z,
            max_s: 1.0,
            target: None,
            start_s: 0.0,
            low_percent: 10.0,
            high_percent: 90.0,
        })
        .judged(&trace, &context());
        assert!(
            (rise.actual.unwrap() - tau * 9f64.ln()).abs() < 2e-3,
            "{rise:?}"
        );
        // 2 % settling time: τ ln 50.
        let settle = Bound::from(Step::SettlingTime {
            signal: Z,
            max_s: 1.0,
            target: None,
            band: SettlingBand::PercentOfStep(2.0),
            hold_s: None,
            start_s: 0.0,
        })
        .judged(&trace, &context());
        assert!(
            (settle.actual.unwrap() - tau * 50f64.ln()).abs() < 2e-3,
            "{settle:?}"
        );
        assert!(settle.pass);
        let overshoot = Bound::from(Step::Overshoot {
            signal: Z,
            max_percent: 0.0,
            target: None,
            start_s: 0.0,
        })
        .judged(&trace, &context());
        assert_eq!(overshoot.actual, Some(0.0));
        let mono = Bound::from(Monotonic {
            signal: Z,
            direction: Direction::Increasing,
            tolerance: 0.0,
            window: Window::default(),
        })
        .judged(&trace, &context());
        assert!(mono.pass, "{mono:?}");
        let mono_down = Bound::from(Monotonic {
            signal: Z,
            direction: Direction::Decreasing,
            tolerance: 0.0,
            window: Window::default(),
        })
        .judged(&trace, &context());
        assert!(!mono_down.pass);
    }

    #[test]
    fn violated_final_bound_states_actual_and_expected() {
        let trace = first_order(0.2);
        let result = Bound::from(Extreme::Final {
            signal: Z,
            value: 0.5,
            tolerance: 0.001,
        })
        .judged(&trace, &context());
        assert!(!result.pass);
        assert_eq!(
            result.message,
            "pose.z final = 1.000 m, expected 0.5000 ± 0.001000 m"
        );
    }

    #[test]
    fn rms_of_a_constant_is_its_magnitude_and_windows_restrict_samples() {
        let trace = first_order(0.2);
        let late = Bound::from(Rms {
            signal: Z,
            max: 1.0,
            window: Window {
                from_s: Some(4.9),
                to_s: None,
            },
        })
        .judged(&trace, &context());
        assert!((late.actual.unwrap() - 1.0).abs() < 1e-9);
        let max_early = Bound::from(Extreme::Max {
            signal: Z,
            value: 0.5,
            window: Window {
                from_s: None,
                to_s: Some(0.1),
            },
            at_end: false,
        })
        .judged(&trace, &context());
        assert!(
            max_early.pass && (max_early.actual.unwrap() - (1.0 - (-0.5f64).exp())).abs() < 1e-12
        );
    }

    #[test]
    fn divergence_fails_every_bound() {
        let trace = first_order(0.2);
        let mut ctx = context();
        ctx.divergence = Some("current not finite at t = 0.1 s".into());
        assert!(
            !Bound::from(Hardware::NoDivergence)
                .judged(&trace, &ctx)
                .pass
        );
        assert!(!Bound::from(Hardware::LegStroke).judged(&trace, &ctx).pass);
    }

    /// z(t) = 1 − e^(−t/τ) as an error signal e = −e^(−t/τ), which has no reference: the step
    /// aims at its own final value, known only at the end.
    #[test]
    fn a_step_without_reference_aims_at_its_final_value() {
        let tau = 0.2;
        let error_z = SignalId::new(SignalGroup::Error, 2);
        let rows: Vec<SampleRow> = first_order(tau)
            .into_iter()
            .map(|mut row| {
                row[error_z.column()] = row[Z.column()] - 1.0;
                row
            })
            .collect();
        let settle = Bound::from(Step::SettlingTime {
            signal: error_z,
            max_s: 1.0,
            target: None,
            band: SettlingBand::PercentOfStep(2.0),
            hold_s: Some(0.5),
            start_s: 0.0,
        })
        .judged(&rows, &context());
        // The final value is −e^(−25), so the band is 2 % of a step of about 1: τ ln 50.
        assert!(
            (settle.actual.unwrap() - tau * 50f64.ln()).abs() < 2e-3,
            "{settle:?}"
        );
        let never = Bound::from(Step::SettlingTime {
            signal: error_z,
            max_s: 1.0,
            target: Some(0.5),
            band: SettlingBand::Absolute(0.01),
            hold_s: None,
            start_s: 0.0,
        })
        .judged(&rows, &context());
        assert_eq!(never.actual, None);
        assert!(
            never
                .message
                .contains("never settled into 0.5000 ± 0.01000"),
            "{never:?}"
        );
    }
}
