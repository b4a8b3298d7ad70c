//! Scenario files: parse (serde-saphyr, positions on every error) and resolve into a
//! [`Scenario`] ready to run: parameters with overrides, integrator, initial state,
//! controller, reference and bounds, all checked.

pub mod schema;

use crate::bounds::Bound;
use crate::error::InputError;
use crate::reference::{BaseReference, Interpolation, Offset, Pose, ReferenceTrajectory};
use schema::{Expectation, OffsetSpec, ScenarioFile};
use serde_saphyr::{Location, Spanned};

/// A 1-based line and column in the scenario text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Pos {
    line: u64,
    column: u64,
}

impl From<Location> for Pos {
    fn from(l: Location) -> Self {
        Pos {
            line: l.line(),
            column: l.column(),
        }
    }
}

impl From<&Location> for Pos {
    fn from(l: &Location) -> Self {
        Pos::from(*l)
    }
}

use std::path::{Path, PathBuf};
use stewart_control::{AnyController, ControllerConfig};
use stewart_model::{
    Backlash, BacklashSensor, Driver, Integrator, Params, ScrewFriction, MAX_PWM_BITS,
};

/// Where to read about every key.
const SCHEMA_HELP: &str = "see scenarios/README.md for every scenario key";

/// Integrator used when a scenario names none: exact on the stiff current, stable at large h.
pub const DEFAULT_INTEGRATOR: Integrator = Integrator::Exponential;
/// Largest default plant step of the `exponential` integrator, s: one plant step per period at
/// 1 kHz. Its error against rk4 at h = 10 µs on the suite (overshoot, rise, settling, RMS error,
/// final pose, energy) is tabulated in model/README.md and bounded by
/// model/tests/default_step_accuracy.rs.
pub const DEFAULT_EXPONENTIAL_MAX_STEP_S: f64 = 1e-3;

/// The default plant step: the period divided by the smallest whole number that brings the step
/// to at most half the integrator's stability limit (`euler`, `rk4`: limit·L/R) or to at most
/// [`DEFAULT_EXPONENTIAL_MAX_STEP_S`] (`exponential`).
pub fn default_plant_step_s(params: &Params, integrator: Integrator, period_s: f64) -> f64 {
    let max_step_s = match integrator.stability_limit_in_time_constants() {
        Some(factor) => {
            0.5 * factor
                * stewart_model::ActuatorConstants::from_params(params).electrical_time_constant_s()
        }
        None => DEFAULT_EXPONENTIAL_MAX_STEP_S,
    };
    period_s / (period_s / max_step_s).ceil().max(1.0)
}

/// The most controller periods a run may have: one hour at 1 kHz. A sample costs about 1100
/// bytes of MCAP, so the longest run records about 4.0 GB.
pub const MAX_PERIODS: u64 = 3_600_000;

/// Shortest and longest controller period accepted, s.
const MIN_PERIOD_S: f64 = 1e-5;
const MAX_PERIOD_S: f64 = 1.0;

/// Whether `period_s` is a whole number of microseconds (the protocol's unit).
fn is_whole_microseconds(period_s: f64) -> bool {
    let us = period_s * 1e6;
    (us - us.round()).abs() < 1e-6
}

/// A scenario that passed every check and can be run.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    /// The file as given on the command line.
    pub file: PathBuf,
    /// The file's text (recorded in the MCAP metadata).
    pub yaml_text: String,
    pub description: String,
    pub expect: Expectation,
    /// `compare:`: the task of the cross-law comparison this run belongs to.
    pub compare: Option<CompareTask>,
    pub duration_s: f64,
    pub params: Params,
    pub integrator: Integrator,
    pub plant_step_s: f64,
    /// `model.screw_friction` per leg (all zero without it).
    pub screw_friction: ScrewFriction,
    /// `model.driver` per leg (the ideal bridge without it).
    pub driver: Driver,
    /// `model.backlash` per leg (none without it).
    pub backlash: Backlash,
    pub initial_pose: Pose,
    pub initial_pose_rate: Pose,
    pub controller: ControllerConfig,
    pub controller_period_s: f64,
    pub reference: ReferenceTrajectory,
    pub bounds: Vec<Bound>,
    /// Seed of the random faults.
    pub seed: u64,
    pub faults: crate::fault::FaultPlan,
    /// What the reference asks of the hardware (`reference_check`); with
    /// `reference_checks: warn` it may hold a violation.
    pub reference_report: Option<crate::reference_check::ReferenceReport>,
    /// `link.mode`, when the file declares it.
    pub link: Option<DeclaredLinkMode>,
}

/// A scenario's `link.mode` and where the file declares it (for batch-level errors).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeclaredLinkMode {
    pub mode: schema::LinkMode,
    pub line: u64,
    pub column: u64,
}

/// A scenario's `compare:` task and where the file declares it (for batch-level errors).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CompareTask {
    pub task: String,
    pub line: u64,
    pub column: u64,
}

/// The longest scenario name (a sweep variant's name included), bytes: the files named after
/// a run must fit the 255-byte file-name limit, and the longest of them,
/// `plots/<name>_error_orientation.svg`, adds 22 bytes (`<name>.firmware.defmt` 15,
/// `<name>.mcap` 5).
pub const MAX_NAME_BYTES: usize = 233;

/// A run name too long for the files named after it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the scenario name is {bytes} bytes long, more than the limit of {MAX_NAME_BYTES} (files named after it, such as plots/<name>_error_orientation.svg, must fit 255 bytes): `{start}…`")]
pub struct NameTooLong {
    pub bytes: usize,
    /// The name's first 40 characters.
    pub start: String,
}

/// Checks that the files named after the run `name` have valid names (≤ 255 bytes).
pub fn check_name_length(name: &str) -> Result<(), NameTooLong> {
    if name.len() > MAX_NAME_BYTES {
        Err(NameTooLong {
            bytes: name.len(),
            start: name.chars().take(40).collect(),
        })
    } else {
        Ok(())
    }
}

/// Whether `name` is usable as a scenario or task name: letters, digits, `_` and `-`.
fn is_plain_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

impl Scenario {
    /// Number of controller periods in the run (samples recorded = this + 1).
    pub fn period_count(&self) -> u64 {
        (self.duration_s / self.controller_period_s).round() as u64
    }

    /// Whether the file declares `link.mode: pipelined` (PROTOCOL.md §13).
    pub fn declares_pipelined(&self) -> bool {
        self.link
            .is_some_and(|link| link.mode == schema::LinkMode::Pipelined)
    }
}

/// Reads, parses and checks one scenario file (one without `sweep:`; sweeps go through
/// `crate::sweep::plan`; the runner itself goes through that).
pub fn load(file: &Path) -> Result<Scenario, InputError> {
    let text = crate::input_file::read_text(
        file,
        crate::input_file::MAX_SCENARIO_BYTES,
        "a scenario file",
    )
    .map_err(|e| {
        InputError::new(file, format!("cannot read the scenario: {e}")).help(read_help(&e))
    })?;
    load_text(file, &text)
}

/// Parses and checks scenario `text` read from `file` (paths in it are relative to `file`).
pub fn load_text(file: &Path, text: &str) -> Result<Scenario, InputError> {
    let parsed: ScenarioFile = serde_saphyr::from_str_with_options(text, yaml_options())
        .map_err(|e| yaml_error(file, &e))?;
    if let Some(sweep) = &parsed.sweep {
        return Err(InputError::new(
            file,
            "this scenario has a `sweep:`; it runs as its variants",
        )
        .at(sweep.referenced.line(), sweep.referenced.column())
        .help("expand it with crate::sweep::plan (stewart-run and validate do)"));
    }
    Resolver { file, text }.resolve(parsed)
}

/// The most YAML nodes (keys, values, lists, mappings) a scenario file may hold: room for
/// 100 000 waypoints (11 nodes each), ten times the parser's default of 250 000.
pub const MAX_YAML_NODES: usize = 2_500_000;

/// The parser's options for scenario files: serde-saphyr's limits (aliases, depth, documents)
/// but [`MAX_YAML_NODES`] nodes (and two events per node).
pub fn yaml_options() -> serde_saphyr::Options {
    serde_saphyr::options! {
        budget: serde_saphyr::budget! {
            max_nodes: MAX_YAML_NODES,
            max_events: 2 * MAX_YAML_NODES,
        },
    }
}

/// What to say for an error that names the parser's internals ("set DuplicateKeyPolicy in
/// Options", "use from_str_multiple", "budget breached: Nodes { … }"): the message and the help
/// in the scenario's terms, or `None` for the other errors.
fn plain_yaml_error(message: &str) -> Option<(String, String)> {
    if let Some(rest) = message.strip_prefix("duplicate mapping key: ") {
        let key = rest
            .split(", set DuplicateKeyPolicy")
            .next()
            .unwrap_or(rest);
        return Some((
            format!("the key `{key}` appears a second time in this mapping"),
            "remove one of the two (a YAML mapping holds each key once)".to_string(),
        ));
    }
    if message.starts_with("multiple YAML documents detected") {
        return Some((
            "a second YAML document starts here (a `---` line): a scenario file holds one scenario"
                .to_string(),
            "remove the `---` line, or put each scenario in a file of its own".to_string(),
        ));
    }
    if let Some(rest) = message.strip_prefix("budget breached: ") {
        let limit = rest.split([' ', '{']).next().unwrap_or(rest).to_lowercase();
        return Some(if limit == "nodes" || limit == "events" {
            (
                format!(
                    "the file holds more than {MAX_YAML_NODES} YAML values (keys, numbers, \
                     lists), the most a scenario may have (about 200 000 waypoints)"
                ),
                "give a long trajectory as a CSV file (`reference: csv: path.csv`, \
                 scenarios/README.md)"
                    .to_string(),
            )
        } else {
            (
                format!("the YAML goes beyond the parser's limit on {limit}"),
                "simplify the file: fewer anchors and aliases, less nesting".to_string(),
            )
        });
    }
    None
}

/// The help for a scenario file that cannot be read.
pub fn read_help(error: &std::io::Error) -> &'static str {
    if error.kind() == std::io::ErrorKind::InvalidData && error.to_string().contains("UTF-8") {
        "the file is not UTF-8 text: save it as UTF-8 (scenarios are YAML text files such as \
         scenarios/fig4_constant_voltage.yaml)"
    } else {
        "check the path; scenarios are YAML files such as scenarios/fig4_constant_voltage.yaml"
    }
}

/// Converts a serde-saphyr error into an [`InputError`] with the position and a hint.
fn yaml_error(file: &Path, error: &serde_saphyr::Error) -> InputError {
    let rendered = error.without_snippet().to_string();
    // serde-saphyr appends " at line L, column C"; the position goes in front instead.
    let message = match rendered.rfind(" at line ") {
        Some(i) => rendered[..i].to_string(),
        None => rendered.clone(),
    };
    let (message, help) = match plain_yaml_error(&message) {
        Some(plain) => plain,
        None => {
            let help = yaml_help(&message);
            (message, help)
        }
    };
    let err = InputError::new(file, message).help(help);
    match error.location() {
        Some(location) => err.at_location(&location),
        None => err.at(1, 1),
    }
}

/// The help for a parser message about the scenario's schema or syntax.
fn yaml_help(message: &str) -> String {
    if message.contains("unknown field") {
        format!("remove or rename the key (the valid keys are listed above); {SCHEMA_HELP}")
    } else if message.contains("unknown variant") {
        format!("use one of the listed names; {SCHEMA_HELP}")
    } else if message.contains("missing field") {
        format!("add the key; {SCHEMA_HELP}")
    } else if message.contains("invalid type") || message.contains("invalid floating") {
        format!("give a value of the expected type (numbers are plain decimals such as 0.25); {SCHEMA_HELP}")
    } else if message.contains("end of input") {
        format!("the file is empty or ends early; a scenario needs at least `duration_s` and `controller`; {SCHEMA_HELP}")
    } else {
        "fix the YAML syntax at this position (indentation, brackets, `key: value`)".to_string()
    }
}

/// The columns of a reference CSV file, named in its header line (in any order).
const CSV_COLUMNS: [&str; 7] = ["t_s", "x", "y", "z", "roll", "pitch", "yaw"];

/// Maps each of [`CSV_COLUMNS`] to its position in the CSV `header` (line `line` of `path`);
/// an unknown, repeated or missing column name is an error, and so is a first line of numbers.
fn csv_columns(path: &Path, line: u64, header: &str) -> Result<[usize; 7], InputError> {
    let error = |message: String| {
        InputError::new(path, message).at(line, 1).help(
            "start the file with the header line `t_s,x,y,z,roll,pitch,yaw` (columns in any order, each once)",
        )
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    if names.iter().any(|n| n.parse::<f64>().is_ok()) {
        return Err(error(
            "the first line holds numbers, not the column names: the file has no header line"
                .to_string(),
        ));
    }
    let mut columns = [usize::MAX; 7];
    for (position, name) in names.iter().enumerate() {
        let Some(k) = CSV_COLUMNS.iter().position(|c| c == name) else {
            return Err(error(format!(
                "unknown column `{name}` (the columns are {})",
                CSV_COLUMNS.join(", ")
            )));
        };
        if columns[k] != usize::MAX {
            return Err(error(format!("column `{name}` is named twice")));
        }
        columns[k] = position;
    }
    let missing: Vec<&str> = (0..7)
        .filter(|&k| columns[k] == usize::MAX)
        .map(|k| CSV_COLUMNS[k])
        .collect();
    if !missing.is_empty() {
        return Err(error(format!("missing column(s) {}", missing.join(", "))));
    }
    Ok(columns)
}

struct Resolver<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Resolver<'_> {
    fn error(&self, at: impl Into<Pos>, message: impl Into<String>) -> InputError {
        let at = at.into();
        InputError::new(self.file, message).at(at.line, at.column)
    }

    fn finite(&self, value: &Spanned<f64>, key: &str) -> Result<f64, InputError> {
        if value.value.is_finite() {
            Ok(value.value)
        } else {
            Err(self
                .error(
                    value.referenced,
                    format!("`{key}` is {}, not a finite number", value.value),
                )
                .help(format!("give `{key}` a finite number")))
        }
    }

    fn positive(&self, value: &Spanned<f64>, key: &str) -> Result<f64, InputError> {
        let v = self.finite(value, key)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self
                .error(
                    value.referenced,
                    format!("`{key}` must be positive, got {v}"),
                )
                .help(format!("give `{key}` a value greater than 0")))
        }
    }

    fn finite_pose(&self, pose: &Spanned<[f64; 6]>, key: &str) -> Result<Pose, InputError> {
        match pose.value.iter().position(|v| !v.is_finite()) {
            None => Ok(pose.value),
            Some(i) => Err(self
                .error(
                    pose.referenced,
                    format!(
                        "`{key}` component {} ({}) is {}, not a finite number",
                        i + 1,
                        crate::signals::POSE_AXES[i],
                        pose.value[i]
                    ),
                )
                .help("poses are [x, y, z, roll, pitch, yaw] in metres and radians")),
        }
    }

    fn resolve(&self, file: ScenarioFile) -> Result<Scenario, InputError> {
        let name = match &file.name {
            Some(name) => {
                if !is_plain_name(&name.value) {
                    return Err(self
                        .error(
                            name.referenced,
                            format!("scenario name `{}` is not a valid file name", name.value),
                        )
                        .help(
                            "use letters, digits, `_` and `-` only (it names <out>/<name>.mcap)",
                        ));
                }
                name.value.clone()
            }
            None => self
                .file
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scenario".to_string()),
        };
        if let Err(too_long) = check_name_length(&name) {
            let at = file
                .name
                .as_ref()
                .map_or(Pos { line: 1, column: 1 }, |n| n.referenced.into());
            return Err(self.error(at, too_long.to_string()).help(format!(
                "give the scenario a shorter `name:` (at most {MAX_NAME_BYTES} bytes)"
            )));
        }
        let compare = match &file.compare {
            Some(task) if is_plain_name(&task.value) => Some(CompareTask {
                task: task.value.clone(),
                line: task.referenced.line(),
                column: task.referenced.column(),
            }),
            Some(task) => {
                return Err(self
                    .error(
                        task.referenced,
                        format!("`compare: {}` is not a valid task name", task.value),
                    )
                    .help("name the task the compared laws share with letters, digits, `_` and `-`, e.g. `compare: heave_step`"))
            }
            None => None,
        };
        let duration_s = self.positive(&file.duration_s, "duration_s")?;
        let mut params = self.params(&file.model)?;
        let (controller, controller_period_s) = self.controller(&file.controller)?;
        let periods = self.periods(&file.duration_s, controller_period_s)?;
        let faults = crate::fault::resolve(self.file, &file.faults, controller_period_s, periods)?;
        faults.adjust_params(&mut params);
        let integrator = self.integrator(&file.model)?;
        let plant_step_s =
            self.plant_step(&file.model, integrator, controller_period_s, &params)?;
        let screw_friction = self.screw_friction(&file.model, integrator)?;
        let driver = self.driver(&file.model, integrator)?;
        let backlash = self.backlash(&file.model, integrator)?;
        let home = params.home.as_pose();
        let initial_pose = match &file.initial.pose {
            Some(pose) => {
                let value = self.finite_pose(pose, "initial.pose")?;
                self.reachable(&params, &value, Pos::from(pose.referenced), "initial.pose")?;
                value
            }
            None => home,
        };
        let initial_pose_rate = match &file.initial.pose_rate {
            Some(rate) => self.finite_pose(rate, "initial.pose_rate")?,
            None => [0.0; 6],
        };
        let reference = self.reference(&file.reference, initial_pose)?;
        let bounds = crate::bounds::resolve(&file.bounds, self.file)?;
        let scenario = Scenario {
            name,
            file: self.file.to_path_buf(),
            yaml_text: self.text.to_string(),
            description: file.description.clone(),
            expect: file.expect,
            compare,
            duration_s,
            params,
            integrator,
            plant_step_s,
            screw_friction,
            driver,
            backlash,
            initial_pose,
            initial_pose_rate,
            controller,
            controller_period_s,
            reference,
            bounds,
            seed: file.seed.as_ref().map_or(0, |s| s.value),
            faults,
            reference_report: None,
            link: file.link.as_ref().map(|link| DeclaredLinkMode {
                mode: link.mode.value,
                line: link.mode.referenced.line(),
                column: link.mode.referenced.column(),
            }),
        };
        self.plant_accepts(&scenario, &file)?;
        self.reference_followable(scenario, &file)
    }

    /// The run's controller periods: `duration_s` must be a whole number of them, and at most
    /// [`MAX_PERIODS`].
    fn periods(&self, duration: &Spanned<f64>, period_s: f64) -> Result<u64, InputError> {
        let d = duration.value;
        let periods = d / period_s;
        if periods > MAX_PERIODS as f64 + 0.5 {
            return Err(self
                .error(
                    duration.referenced,
                    format!("`duration_s` = {d} s is {} controller periods of {period_s} s, more than the limit of {MAX_PERIODS}", crate::format::sig4(periods)),
                )
                .help(format!("shorten the run to at most {} s at this period (scenarios/README.md, \"Limits\")", (MAX_PERIODS as f64 * period_s * 1e6).round() / 1e6)));
        }
        if (periods - periods.round()).abs() > 1e-6 {
            // The next whole number of periods, in whole microseconds like the period.
            let next_s = (periods.ceil().max(1.0) * period_s * 1e6).round() / 1e6;
            return Err(self
                .error(
                    duration.referenced,
                    format!("`duration_s` = {d} s is not a whole number of controller periods ({period_s} s)"),
                )
                .help(format!("give a multiple of controller.period_s, e.g. `duration_s: {next_s}`")));
        }
        Ok(periods.round() as u64)
    }

    fn params(&self, model: &schema::ModelSpec) -> Result<Params, InputError> {
        let mut params = match &model.params_file {
            None => Params::default(),
            Some(path) => {
                let full = self.relative(&path.value);
                let text = crate::input_file::read_text(
                    &full,
                    crate::input_file::MAX_PARAMS_BYTES,
                    "a parameter file",
                )
                .map_err(|e| {
                    self.error(
                        path.referenced,
                        format!("cannot read parameter file {}: {e}", full.display()),
                    )
                    .help("the path is relative to the scenario file")
                })?;
                Params::from_yaml_str(&text).map_err(|e| {
                    InputError::new(&full, e.to_string())
                        .help("fix the parameter file (its keys mirror `stewart-run inspect --json` params)")
                })?
            }
        };
        for (path, value) in &model.params {
            let v = self.finite(value, &format!("model.params.{path}"))?;
            params.set_path(path, v).map_err(|e| {
                self.error(value.referenced, e.to_string())
                    .help("use a dotted path such as `motor.resistance_ohm` from the list above")
            })?;
        }
        params.validate().map_err(|e| {
            let location = model
                .params
                .values()
                .next()
                .map(|v| v.referenced)
                .or(model.params_file.as_ref().map(|p| p.referenced));
            let err = InputError::new(self.file, format!("invalid parameter set: {e}"))
                .help("change the override so the parameter set is physical");
            match location {
                Some(l) => err.at(l.line(), l.column()),
                None => err.at(1, 1),
            }
        })?;
        Ok(params)
    }

    fn integrator(&self, model: &schema::ModelSpec) -> Result<Integrator, InputError> {
        match &model.integrator {
            None => Ok(DEFAULT_INTEGRATOR),
            Some(name) => serde_json::from_value(serde_json::Value::String(name.value.clone())).map_err(|_| {
                self.error(name.referenced, format!("unknown integrator `{}`", name.value))
                    .help("use `euler` (the paper's forward Euler, eqs. 16–20), `rk4` or `exponential`")
            }),
        }
    }

    /// `key` is solved inside the exponential step: the error at `model.integrator` (or at the
    /// effect's own key, `effect_at`, when the integrator is not written).
    fn needs_exponential(
        &self,
        model: &schema::ModelSpec,
        effect_at: Location,
        key: &str,
        integrator: Integrator,
        why: &str,
    ) -> InputError {
        let at = model
            .integrator
            .as_ref()
            .map_or(effect_at, |i| i.referenced);
        self.error(
            at,
            format!("{key} needs the exponential integrator, not {integrator}"),
        )
        .help(format!(
            "remove `model.integrator` or set it to `exponential`: {why}"
        ))
    }

    /// `model.screw_friction` on its legs, checked (levels in range, integrator exponential).
    fn screw_friction(
        &self,
        model: &schema::ModelSpec,
        integrator: Integrator,
    ) -> Result<ScrewFriction, InputError> {
        let mut friction = ScrewFriction::default();
        let Some(spec) = &model.screw_friction else {
            return Ok(friction);
        };
        let s = &spec.value;
        let coulomb_n = self.finite(&s.coulomb_n, "model.screw_friction.coulomb_n")?;
        let static_n = self.finite(&s.static_n, "model.screw_friction.static_n")?;
        let stribeck_m_s = self.finite(
            &s.stribeck_velocity_m_s,
            "model.screw_friction.stribeck_velocity_m_s",
        )?;
        let legs = crate::fault::actuator_legs(self.file, spec.referenced, s.legs.as_ref(), false)?;
        for leg in legs {
            friction.coulomb_n[leg] = coulomb_n;
            friction.static_n[leg] = static_n;
            friction.stribeck_velocity_m_s[leg] = stribeck_m_s;
        }
        friction.validate().map_err(|e| {
            let at = match e.field {
                "coulomb_n" => s.coulomb_n.referenced,
                "static_n" => s.static_n.referenced,
                _ => s.stribeck_velocity_m_s.referenced,
            };
            self.error(at, format!("model.screw_friction: {e}")).help(
                "use 0 ≤ coulomb_n ≤ static_n (N along the leg) and a positive \
                 stribeck_velocity_m_s (m/s) when static_n > coulomb_n",
            )
        })?;
        if friction.is_on() && integrator != Integrator::Exponential {
            return Err(self.needs_exponential(
                model,
                spec.referenced,
                "model.screw_friction",
                integrator,
                "the friction's stick state is solved in that step",
            ));
        }
        Ok(friction)
    }

    /// `model.driver` on its legs, checked (a positive current limit, 1–16 PWM bits; the limit
    /// needs the exponential integrator).
    fn driver(
        &self,
        model: &schema::ModelSpec,
        integrator: Integrator,
    ) -> Result<Driver, InputError> {
        let mut driver = Driver::default();
        let Some(spec) = &model.driver else {
            return Ok(driver);
        };
        let s = &spec.value;
        let limit_a = match &s.current_limit_a {
            Some(v) => {
                let value = self.finite(v, "model.driver.current_limit_a")?;
                if value <= 0.0 {
                    return Err(self
                        .error(
                            v.referenced,
                            format!("model.driver.current_limit_a = {value} A is not positive"),
                        )
                        .help("give the limit in amperes (> 0), or leave the key out for none"));
                }
                value
            }
            None => 0.0,
        };
        let bits = match &s.pwm_bits {
            Some(v) => {
                let n = v.value;
                if !(n.fract() == 0.0 && (1.0..=f64::from(MAX_PWM_BITS)).contains(&n)) {
                    return Err(self
                        .error(v.referenced, format!("model.driver.pwm_bits = {n} is not a whole number of bits from 1 to {MAX_PWM_BITS}"))
                        .help("give the timer's resolution in bits (e.g. 10), or leave the key out for a continuous duty"));
                }
                n as u32
            }
            None => 0,
        };
        let legs = crate::fault::actuator_legs(self.file, spec.referenced, s.legs.as_ref(), false)?;
        let (dead_time_s, frequency_hz) = match (&s.dead_time_s, &s.pwm_frequency_hz) {
            (None, None) => (0.0, 0.0),
            (Some(t), Some(f)) => {
                let t_value = self.finite(t, "model.driver.dead_time_s")?;
                let f_value = self.finite(f, "model.driver.pwm_frequency_hz")?;
                if t_value < 0.0 {
                    return Err(self
                        .error(t.referenced, format!("model.driver.dead_time_s = {t_value} s is negative"))
                        .help("give the bridge's dead time per switching edge in seconds (≥ 0), e.g. 1.0e-6"));
                }
                if !(f_value > 0.0 && 2.0 * t_value * f_value < 1.0) {
                    return Err(self
                        .error(f.referenced, format!("model.driver.pwm_frequency_hz = {f_value} Hz must be positive and below 1/(2·dead_time_s)"))
                        .help("give the PWM frequency in hertz, e.g. 20000"));
                }
                (t_value, f_value)
            }
            (Some(t), None) => {
                return Err(self
                    .error(
                        t.referenced,
                        "model.driver.dead_time_s needs model.driver.pwm_frequency_hz",
                    )
                    .help("add the PWM frequency in hertz, e.g. `pwm_frequency_hz: 20000`"))
            }
            (None, Some(f)) => {
                return Err(self
                    .error(
                        f.referenced,
                        "model.driver.pwm_frequency_hz is only used with model.driver.dead_time_s",
                    )
                    .help("add `dead_time_s` or remove `pwm_frequency_hz`"))
            }
        };
        for leg in legs {
            driver.current_limit_a[leg] = limit_a;
            driver.pwm_bits[leg] = bits;
            driver.dead_time_s[leg] = dead_time_s;
            driver.pwm_frequency_hz[leg] = frequency_hz;
        }
        if driver.limits_current() && integrator != Integrator::Exponential {
            return Err(self.needs_exponential(
                model,
                spec.referenced,
                "model.driver.current_limit_a",
                integrator,
                "the limit is held in that step's closed-form current",
            ));
        }
        Ok(driver)
    }

    /// `model.backlash` on its legs, checked (a width ≥ 0, integrator exponential).
    fn backlash(
        &self,
        model: &schema::ModelSpec,
        integrator: Integrator,
    ) -> Result<Backlash, InputError> {
        let mut backlash = Backlash::default();
        let Some(spec) = &model.backlash else {
            return Ok(backlash);
        };
        let s = &spec.value;
        let width_m = self.finite(&s.width_m, "model.backlash.width_m")?;
        if width_m < 0.0 {
            return Err(self
                .error(
                    s.width_m.referenced,
                    format!("model.backlash.width_m = {width_m} m is negative"),
                )
                .help("give the dead band's width along the leg in metres (≥ 0), e.g. 0.0001"));
        }
        let legs = crate::fault::actuator_legs(self.file, spec.referenced, s.legs.as_ref(), false)?;
        for leg in legs {
            backlash.width_m[leg] = width_m;
        }
        backlash.sensor = match s.sensor {
            schema::BacklashSensorSpec::Motor => BacklashSensor::Motor,
            schema::BacklashSensorSpec::Leg => BacklashSensor::Leg,
        };
        if backlash.is_on() && integrator != Integrator::Exponential {
            return Err(self.needs_exponential(
                model,
                spec.referenced,
                "model.backlash",
                integrator,
                "the contact state is solved in that step",
            ));
        }
        Ok(backlash)
    }

    fn plant_step(
        &self,
        model: &schema::ModelSpec,
        integrator: Integrator,
        period_s: f64,
        params: &Params,
    ) -> Result<f64, InputError> {
        let Some(step) = &model.plant_step_s else {
            return Ok(default_plant_step_s(params, integrator, period_s));
        };
        let h = self.positive(step, "model.plant_step_s")?;
        let ratio = period_s / h;
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 * ratio.max(1.0) {
            return Err(self
                .error(
                    step.referenced,
                    format!(
                        "plant_step_s = {h} s does not divide the controller period {period_s} s"
                    ),
                )
                .help("choose a plant step equal to the period divided by a whole number"));
        }
        Ok(period_s / ratio.round())
    }

    fn reachable(
        &self,
        params: &Params,
        pose: &Pose,
        location: Pos,
        key: &str,
    ) -> Result<(), InputError> {
        let geometry = stewart_model::Geometry::from_params(params);
        let legs = stewart_model::inverse_kinematics(&geometry, pose);
        stewart_model::check_stroke(params, &legs.length_m).map_err(|v| {
            self.error(
                location,
                format!(
                    "`{key}` is unreachable: leg {} would be {:.4} m, outside the stroke [{}, {}] m",
                    v.leg + 1,
                    v.length_m,
                    v.min_m,
                    v.max_m
                ),
            )
            .help("move the pose closer to home (0, 0, 0.25, 0, 0, 0) or widen leg.stroke_min_m / leg.stroke_max_m")
        })
    }

    /// The `controller:` block: `period_s` plus a `stewart_control::ControllerConfig`.
    fn controller(
        &self,
        block: &Spanned<serde_json::Value>,
    ) -> Result<(ControllerConfig, f64), InputError> {
        let location = Pos::from(block.referenced);
        let serde_json::Value::Object(fields) = &block.value else {
            return Err(self.error(location, "`controller` must be a mapping").help(
                "write e.g. `controller: {kind: pid, period_s: 0.001, kp: 400, ki: 0, kd: 4}`",
            ));
        };
        let period_s =
            match fields.get("period_s").and_then(|v| v.as_f64()) {
                Some(p) if (MIN_PERIOD_S..=MAX_PERIOD_S).contains(&p) && is_whole_microseconds(p) => p,
                Some(p) => {
                    return Err(self
                        .error(
                            self.key_location(location, "period_s"),
                            format!("`controller.period_s` = {p} s is not a whole number of microseconds between {MIN_PERIOD_S} and {MAX_PERIOD_S} s"),
                        )
                        .help("the protocol carries the period in µs; give e.g. 0.001 (1 kHz) or 0.005 (200 Hz)"))
                }
                None => return Err(self
                    .error(location, "`controller.period_s` is missing or not a number")
                    .help(
                        "give the controller sampling period in seconds, e.g. `period_s: 0.001`",
                    )),
            };
        let config = self.controller_config(location, fields)?;
        AnyController::new(&config).map_err(|e| {
            let key = e.field.split(['[', '.']).next().unwrap_or(e.field);
            self.error(
                self.key_location(location, key),
                format!("invalid controller: {e}"),
            )
            .help("fix the controller setting named above")
        })?;
        Ok((config, period_s))
    }

    fn controller_config(
        &self,
        location: Pos,
        fields: &serde_json::Map<String, serde_json::Value>,
    ) -> Result<ControllerConfig, InputError> {
        let with_period = serde_json::Value::Object(fields.clone());
        let first = serde_json::from_value::<ControllerConfig>(with_period);
        let error = match first {
            Ok(config) => return Ok(config),
            Err(e) => e,
        };
        // Laws without their own `period_s` (open loop) reject it; the runner owns it.
        if error.to_string().contains("unknown field `period_s`") {
            let mut without = fields.clone();
            without.remove("period_s");
            if let Ok(config) = serde_json::from_value::<ControllerConfig>(
                serde_json::Value::Object(without.clone()),
            ) {
                return Ok(config);
            }
            return Err(self.controller_error(
                location,
                serde_json::from_value::<ControllerConfig>(serde_json::Value::Object(without))
                    .err(),
            ));
        }
        Err(self.controller_error(location, Some(error)))
    }

    fn controller_error(&self, location: Pos, error: Option<serde_json::Error>) -> InputError {
        let message = error.map_or_else(
            || "invalid controller".to_string(),
            |e| {
                let text = e.to_string();
                match text.rfind(" at line ") {
                    Some(i) => text[..i].to_string(),
                    None => text,
                }
            },
        );
        // Point at the offending key when the message names one.
        let named_key = message
            .split('`')
            .nth(1)
            .filter(|_| message.starts_with("unknown field") || message.starts_with("invalid"))
            .map(str::to_string);
        let at = named_key.map_or(location, |k| self.key_location(location, &k));
        self.error(at, format!("controller: {message}"))
            .help("`kind: pid` takes kp, ki, kd, form, anti_windup, derivative, derivative_filter_tau_s, output_limit_v; `kind: open_loop` takes a voltage source; see scenarios/README.md")
    }

    /// The line of `key:` at or after `block` (best effort; falls back to the block itself).
    fn key_location(&self, block: Pos, key: &str) -> Pos {
        let start_line = block.line as usize;
        for (i, line) in self
            .text
            .lines()
            .enumerate()
            .skip(start_line.saturating_sub(1))
        {
            let trimmed = line.trim_start();
            if trimmed.starts_with(&format!("{key}:"))
                || line.contains(&format!(" {key}:"))
                || line.contains(&format!("{{{key}:"))
            {
                let column = line.find(key).unwrap_or(0) as u64 + 1;
                return Pos {
                    line: i as u64 + 1,
                    column,
                };
            }
        }
        block
    }

    fn relative(&self, path: &str) -> PathBuf {
        let p = Path::new(path);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.file.parent().unwrap_or(Path::new(".")).join(p)
        }
    }

    fn reference(
        &self,
        spec: &schema::ReferenceSpec,
        initial: Pose,
    ) -> Result<ReferenceTrajectory, InputError> {
        let sources = [
            spec.hold.is_some(),
            spec.waypoints.is_some(),
            spec.csv.is_some(),
        ];
        if sources.iter().filter(|s| **s).count() > 1 {
            let location = spec
                .waypoints
                .as_ref()
                .map(|w| Pos::from(w.referenced))
                .or(spec.csv.as_ref().map(|c| Pos::from(c.referenced)))
                .unwrap_or(Pos { line: 1, column: 1 });
            return Err(self
                .error(
                    location,
                    "`reference` has more than one of `hold`, `waypoints`, `csv`",
                )
                .help(
                    "keep one absolute source; add steps, ramps, sines and circles under `add`",
                ));
        }
        let base = if let Some(hold) = &spec.hold {
            BaseReference::Hold(self.finite_pose(hold, "reference.hold")?)
        } else if let Some(waypoints) = &spec.waypoints {
            let points: Vec<(f64, Pose)> = waypoints
                .value
                .points
                .iter()
                .map(|p| (p.t_s, p.pose))
                .collect();
            self.check_points(
                &points,
                Pos::from(waypoints.referenced),
                "reference.waypoints",
            )?;
            BaseReference::Waypoints {
                interpolation: waypoints.value.interpolation,
                points,
            }
        } else if let Some(csv) = &spec.csv {
            let points = self.read_csv(csv)?;
            BaseReference::Waypoints {
                interpolation: Interpolation::Linear,
                points,
            }
        } else {
            BaseReference::Hold(initial)
        };
        let mut offsets = Vec::new();
        for offset in &spec.add {
            offsets.push(self.offset(offset)?);
        }
        Ok(ReferenceTrajectory { base, offsets })
    }

    fn check_points(
        &self,
        points: &[(f64, Pose)],
        location: Pos,
        key: &str,
    ) -> Result<(), InputError> {
        if points.is_empty() {
            return Err(self
                .error(location, format!("`{key}` has no points"))
                .help("give at least one `{t_s, pose}` point"));
        }
        for (i, (t, pose)) in points.iter().enumerate() {
            if !t.is_finite() || pose.iter().any(|v| !v.is_finite()) {
                return Err(self
                    .error(
                        location,
                        format!(
                            "`{key}` point {} has a value that is not a finite number",
                            i + 1
                        ),
                    )
                    .help("give finite times and poses"));
            }
            if i > 0 && *t <= points[i - 1].0 {
                return Err(self
                    .error(location, format!("`{key}` point {} at t = {t} s does not come after the previous point (t = {} s)", i + 1, points[i - 1].0))
                    .help("list points in strictly increasing time"));
            }
        }
        Ok(())
    }

    fn read_csv(&self, csv: &Spanned<String>) -> Result<Vec<(f64, Pose)>, InputError> {
        let path = self.relative(&csv.value);
        let text = crate::input_file::read_text(
            &path,
            crate::input_file::MAX_CSV_BYTES,
            "a reference CSV file",
        )
        .map_err(|e| {
            self.error(
                csv.referenced,
                format!("cannot read reference CSV {}: {e}", path.display()),
            )
            .help("the path is relative to the scenario file")
        })?;
        let mut points = Vec::new();
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, line)| !line.trim().is_empty() && !line.trim_start().starts_with('#'));
        let columns = match lines.next() {
            Some((i, header)) => csv_columns(&path, i as u64 + 1, header)?,
            None => [0; 7],
        };
        for (i, line) in lines {
            let values: Result<Vec<f64>, _> =
                line.split(',').map(|v| v.trim().parse::<f64>()).collect();
            let row_error = |what: &str| {
                InputError::new(&path, what.to_string())
                    .at(i as u64 + 1, 1)
                    .help("each row has a number for every column of the header line (`t_s,x,y,z,roll,pitch,yaw`: s, m, rad)")
            };
            let values = values.map_err(|e| row_error(&format!("not a number: {e}")))?;
            if values.len() != CSV_COLUMNS.len() {
                return Err(row_error(&format!(
                    "expected {} columns (as in the header), found {}",
                    CSV_COLUMNS.len(),
                    values.len()
                )));
            }
            if values.iter().any(|v| !v.is_finite()) {
                return Err(row_error("a value is not a finite number"));
            }
            let t = values[columns[0]];
            if let Some((last_t, _)) = points.last() {
                if t <= *last_t {
                    return Err(row_error(&format!("time {t} s does not increase")));
                }
            }
            points.push((t, std::array::from_fn(|k| values[columns[k + 1]])));
        }
        if points.is_empty() {
            return Err(InputError::new(&path, "the CSV has no data rows")
                .at(1, 1)
                .help("add rows `t_s,x,y,z,roll,pitch,yaw` after the header line"));
        }
        Ok(points)
    }

    fn offset(&self, spec: &Spanned<OffsetSpec>) -> Result<Offset, InputError> {
        let location = Pos::from(spec.referenced);
        let check = |values: &[(&str, f64)]| -> Result<(), InputError> {
            for (key, v) in values {
                if !v.is_finite() {
                    return Err(self
                        .error(location, format!("`{key}` is {v}, not a finite number"))
                        .help(format!("give `{key}` a finite number")));
                }
            }
            Ok(())
        };
        Ok(match spec.value {
            OffsetSpec::Step {
                axis,
                amplitude,
                at_s,
            } => {
                check(&[("amplitude", amplitude), ("at_s", at_s)])?;
                Offset::Step {
                    axis,
                    amplitude,
                    at_s,
                }
            }
            OffsetSpec::Ramp {
                axis,
                rate,
                start_s,
                end_s,
            } => {
                check(&[("rate", rate), ("start_s", start_s), ("end_s", end_s)])?;
                if end_s < start_s {
                    return Err(self.error(location, format!("ramp ends (end_s = {end_s}) before it starts (start_s = {start_s})")).help("make end_s ≥ start_s"));
                }
                Offset::Ramp {
                    axis,
                    rate,
                    start_s,
                    end_s,
                }
            }
            OffsetSpec::Sine {
                axis,
                amplitude,
                frequency_hz,
                phase_rad,
                start_s,
            } => {
                check(&[
                    ("amplitude", amplitude),
                    ("frequency_hz", frequency_hz),
                    ("phase_rad", phase_rad),
                    ("start_s", start_s),
                ])?;
                Offset::Sine {
                    axis,
                    amplitude,
                    frequency_hz,
                    phase_rad,
                    start_s,
                }
            }
            OffsetSpec::Circle {
                radius_m,
                frequency_hz,
                start_s,
            } => {
                check(&[
                    ("radius_m", radius_m),
                    ("frequency_hz", frequency_hz),
                    ("start_s", start_s),
                ])?;
                Offset::Circle {
                    radius_m,
                    frequency_hz,
                    start_s,
                }
            }
        })
    }

    /// Checks the reference against the mechanism and the actuators (`reference_check`); a
    /// violation refuses the scenario unless it says `reference_checks: warn`.
    fn reference_followable(
        &self,
        mut scenario: Scenario,
        file: &ScenarioFile,
    ) -> Result<Scenario, InputError> {
        use crate::reference_check::{check_reference, ReferenceCheckMode, ReferenceCheckSettings};
        let report = check_reference(
            &scenario.params,
            &scenario.reference,
            scenario.controller_period_s,
            scenario.period_count(),
            &ReferenceCheckSettings::default(),
        );
        if let (Some(v), ReferenceCheckMode::Enforce) = (&report.violation, file.reference_checks) {
            let at = self.key_location(Pos { line: 1, column: 1 }, "reference");
            return Err(self.error(at, v.to_string()).help(format!(
                "{}; or set `reference_checks: warn` if the scenario is meant to saturate",
                v.advice()
            )));
        }
        scenario.reference_report = Some(report);
        Ok(scenario)
    }

    /// Builds the plant once, so that every check the model makes (integrator stability,
    /// singular poses) is reported before anything runs, at the key it is about.
    fn plant_accepts(&self, scenario: &Scenario, file: &ScenarioFile) -> Result<(), InputError> {
        use stewart_model::ModelError;
        let Err(e) = stewart_model::Plant::new(
            &scenario.params,
            scenario.integrator,
            scenario.plant_step_s,
            scenario.initial_pose,
            scenario.initial_pose_rate,
        ) else {
            return Ok(());
        };
        let step_location = file
            .model
            .plant_step_s
            .as_ref()
            .map(|s| s.referenced)
            .or(file.model.integrator.as_ref().map(|i| i.referenced));
        let pose_location = file.initial.pose.as_ref().map(|p| p.referenced);
        let (location, help) = match e {
            ModelError::InvalidPlantStep { .. } | ModelError::UnstablePlantStep { .. } => (
                step_location,
                "choose a smaller `model.plant_step_s` or a stable integrator (`rk4`, `exponential`)",
            ),
            ModelError::NonFiniteInitialState
            | ModelError::InitialPoseOutsideStroke(_)
            | ModelError::SingularPose { .. } => (
                pose_location,
                "choose an initial pose inside the workspace, e.g. home (0, 0, 0.25, 0, 0, 0); \
                 `stewart-run inspect --pose x,y,z,roll,pitch,yaw` shows the legs at a pose",
            ),
            _ => (
                step_location.or(pose_location),
                "check the parameter set and the `model` keys",
            ),
        };
        Err(self
            .error(
                location.unwrap_or(file.duration_s.referenced),
                e.to_string(),
            )
            .help(help))
    }
}

#[cfg(test)]
mod yaml_message_tests {
    use super::plain_yaml_error;

    /// The parser's budget message, as serde-saphyr words it, in the scenario's terms.
    #[test]
    fn a_breached_node_budget_names_the_limit_and_the_way_out() {
        let (message, help) =
            plain_yaml_error("budget breached: Nodes { nodes: 2500001 }").unwrap();
        assert!(
            message.contains("more than 2500000 YAML values"),
            "{message}"
        );
        assert!(!message.contains("Nodes {"), "{message}");
        assert!(help.contains("CSV"), "{help}");
        let (message, _) = plain_yaml_error("budget breached: Depth { depth: 65 }").unwrap();
        assert_eq!(message, "the YAML goes beyond the parser's limit on depth");
        assert!(plain_yaml_error("invalid type: string, expected f64").is_none());
    }
}
