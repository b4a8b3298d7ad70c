//! Sweeps (scenario key `sweep:`): one scenario file expands into variants over a grid and/or
//! random draws of any scenario value by dotted path (`controller.kp`, `model.integrator`,
//! `model.plant_step_s`, `model.params.motor.resistance_ohm`, `seed`, …). Variants are named
//! deterministically (`<name>__kp=400,ki=0` for grid points, `<name>__0007` for draws) and
//! made from their index when they run ([`Plan::item`]), so the plan of a sweep of 100 000
//! variants is the size of its file. `stewart_report::sweep_aggregate` turns their results into the `sweeps`
//! section of summary.json.

pub mod metric;

use crate::error::InputError;
use crate::fault::rng::{derived_seed, Rng, Stream};
use crate::scenario::{self, Scenario};
use crate::sweep_schema::{Distribution, SweepSpec};
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where a variant comes from, in summary.json (`variant` of a scenario).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct VariantInfo {
    /// The sweep: the scenario's own name.
    pub sweep: String,
    /// Position in the sweep's expansion (grid points × draws, in order).
    pub index: u64,
    /// The values set in this variant, by dotted path.
    pub params: BTreeMap<String, Value>,
    /// The metric the sweep aggregates (`sweep.metric`).
    pub metric: String,
}

/// The file a run comes from, parsed once and shared by its variants.
#[derive(Debug)]
struct Source {
    file: PathBuf,
    text: String,
    /// The file as a tree without its `sweep:` (only for sweeps).
    tree: Option<Value>,
    /// Line and column of `sweep:` (variant errors point there).
    sweep_at: (u64, u64),
}

/// One run of a batch: a scenario file, or one variant of a sweep.
#[derive(Debug, Clone)]
pub struct RunItem {
    pub name: String,
    source: Arc<Source>,
    /// A scenario file's scenario, resolved (and its reference checked) once when planned;
    /// `None` for a sweep variant, which is resolved from its index each time it is needed.
    resolved: Option<Arc<Scenario>>,
    /// The values of a sweep variant are in `variant.params`.
    pub variant: Option<VariantInfo>,
    /// Relative cost (plant-step evaluations), for longest-first scheduling.
    pub cost: f64,
}

/// Default `sweep.metric`.
pub const DEFAULT_METRIC: &str = "max_error_pose.z";

fn cost_of(scenario: &Scenario) -> f64 {
    let evaluations_per_step = match scenario.integrator {
        stewart_model::Integrator::Rk4 => 4.0,
        stewart_model::Integrator::Euler | stewart_model::Integrator::Exponential => 1.0,
    };
    scenario.duration_s / scenario.plant_step_s * evaluations_per_step
}

impl RunItem {
    /// The scenario of this run, checked (a variant is resolved from its file plus its values).
    pub fn materialize(&self) -> Result<Arc<Scenario>, InputError> {
        if let Some(resolved) = &self.resolved {
            return Ok(Arc::clone(resolved));
        }
        let source = &self.source;
        let Some(tree) = &source.tree else {
            return scenario::load_text(&source.file, &source.text).map(Arc::new);
        };
        let mut tree = tree.clone();
        let params = self.variant.as_ref().map(|v| &v.params);
        for (path, value) in params.into_iter().flatten() {
            set_path(&mut tree, path, value.clone());
        }
        let text = serde_json::to_string_pretty(&tree).expect("a tree of plain values");
        let mut resolved = scenario::load_text(&source.file, &text).map_err(|e| {
            let what = params
                .into_iter()
                .flatten()
                .map(|(p, v)| format!("{p} = {v}"))
                .collect::<Vec<_>>()
                .join(", ");
            InputError::new(
                &source.file,
                format!("sweep variant `{}` ({what}): {}", self.name, e.message),
            )
            .at(source.sweep_at.0, source.sweep_at.1)
            .help(
                e.help
                    .unwrap_or_else(|| "change the swept values".to_string()),
            )
        })?;
        resolved.name = self.name.clone();
        // The variant's text is generated: its positions point at `sweep:`, as its errors do.
        if let Some(link) = resolved.link.as_mut() {
            (link.line, link.column) = source.sweep_at;
        }
        if let Some(variant) = &self.variant {
            if let Some(seed) = variant.params.get("seed").and_then(Value::as_u64) {
                resolved.seed = seed;
            }
        }
        Ok(Arc::new(resolved))
    }
}

/// Sets `path` in a scenario tree. `model.params.<rest>` is one key of the `model.params` map
/// (its keys are themselves dotted paths); elsewhere each dot is one level.
fn set_path(tree: &mut Value, path: &str, value: Value) {
    let parts: Vec<&str> = match path.strip_prefix("model.params.") {
        Some(rest) => vec!["model", "params", rest],
        None => path.split('.').collect(),
    };
    let mut node = tree;
    for part in &parts[..parts.len() - 1] {
        if !node.is_object() {
            *node = Value::Object(Default::default());
        }
        node = node
            .as_object_mut()
            .expect("made an object above")
            .entry(part.to_string())
            .or_insert_with(|| Value::Object(Default::default()));
    }
    if !node.is_object() {
        *node = Value::Object(Default::default());
    }
    node.as_object_mut()
        .expect("made an object above")
        .insert(parts[parts.len() - 1].to_string(), value);
}

/// A value as it appears in a variant name.
fn name_part(value: &Value) -> String {
    let text = match value {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Short names of the swept paths: the last segment, or the whole path where two share it.
fn short_names(paths: &[&String]) -> Vec<String> {
    let last = |p: &str| p.rsplit('.').next().unwrap_or(p).to_string();
    paths
        .iter()
        .map(|p| {
            let short = last(p);
            if paths.iter().filter(|q| last(q) == short).count() > 1 {
                p.to_string()
            } else {
                short
            }
        })
        .collect()
}

fn draw_value(rng: &mut Rng, distribution: Distribution) -> f64 {
    match distribution {
        Distribution::Uniform([lo, hi]) => lo + (hi - lo) * rng.uniform(),
        Distribution::Normal([mu, sigma]) => mu + sigma * rng.standard_normal(),
    }
}

fn number(value: f64) -> Value {
    serde_json::Number::from_f64(value).map_or(Value::Null, Value::Number)
}

/// `sweep.random`, checked.
#[derive(Debug)]
struct RandomPlan {
    count: u64,
    seed: u64,
    /// `(path, distribution)`, paths sorted.
    distributions: Vec<(String, Distribution)>,
}

/// A sweep's variants, generated from their index on demand: the plan of a sweep of 100 000
/// variants is the size of its YAML file.
#[derive(Debug)]
struct SweepPlan {
    source: Arc<Source>,
    base_name: String,
    metric: String,
    /// `(path, short name, values)` per grid path, paths sorted; the last varies fastest.
    grid: Vec<(String, String, Vec<Value>)>,
    /// The random draws.
    random: Option<RandomPlan>,
    /// Whether `seed` is swept itself (then draws get no derived fault seed).
    seed_swept: bool,
    /// Digits of the draw index in names.
    width: usize,
    /// The largest cost of a variant (they are scheduled with it).
    cost: f64,
}

impl SweepPlan {
    fn draws(&self) -> u64 {
        self.random.as_ref().map_or(1, |r| r.count)
    }

    fn len(&self) -> u64 {
        let points: u64 = self.grid.iter().map(|g| g.2.len() as u64).product();
        points * self.draws()
    }

    /// Variant `index` (grid point `index / draws`, draw `index % draws`).
    fn item(&self, index: u64) -> RunItem {
        let (mut point, draw) = (index / self.draws(), index % self.draws());
        let mut chosen: Vec<(&String, &String, &Value)> = Vec::with_capacity(self.grid.len());
        for (path, short, values) in self.grid.iter().rev() {
            let n = values.len() as u64;
            chosen.push((path, short, &values[(point % n) as usize]));
            point /= n;
        }
        chosen.reverse();
        let mut name = self.base_name.clone();
        if !chosen.is_empty() {
            let parts: Vec<String> = chosen
                .iter()
                .map(|(_, short, v)| format!("{short}={}", name_part(v)))
                .collect();
            name = format!("{name}__{}", parts.join(","));
        }
        let mut params: BTreeMap<String, Value> = chosen
            .iter()
            .map(|(path, _, v)| ((*path).clone(), (*v).clone()))
            .collect();
        if let Some(random) = &self.random {
            let seed = random.seed;
            name = format!("{name}__{draw:0width$}", width = self.width);
            // Each draw has its own generator, so any draw can be made without the others.
            let mut rng = Rng::new(derived_seed(seed, draw), Stream::SweepDraws);
            for (path, d) in &random.distributions {
                params.insert(path.clone(), number(draw_value(&mut rng, *d)));
            }
            // Each draw is its own Monte Carlo sample of the random faults too.
            if !self.seed_swept {
                params.insert("seed".to_string(), Value::from(derived_seed(seed, draw)));
            }
        }
        RunItem {
            name,
            source: Arc::clone(&self.source),
            resolved: None,
            variant: Some(VariantInfo {
                sweep: self.base_name.clone(),
                index,
                params,
                metric: self.metric.clone(),
            }),
            cost: self.cost,
        }
    }
}

/// Checks one sweep and returns its plan (every variant is resolved once and dropped).
fn expand(
    file: &Path,
    text: &str,
    sweep_spec: &serde_saphyr::Spanned<SweepSpec>,
    base_name: &str,
) -> Result<SweepPlan, InputError> {
    let at = (sweep_spec.referenced.line(), sweep_spec.referenced.column());
    let spec = &sweep_spec.value;
    let sweep_error = |message: String| InputError::new(file, message).at(at.0, at.1);
    let mut tree: Value = serde_saphyr::from_str_with_options(text, scenario::yaml_options())
        .map_err(|e| sweep_error(format!("cannot read the scenario as a tree: {e}")))?;
    if let Value::Object(map) = &mut tree {
        map.remove("sweep");
    }
    let metric = spec
        .metric
        .as_ref()
        .map_or(DEFAULT_METRIC.to_string(), |m| m.value.clone());
    if !metric::is_known_metric(&metric) {
        let loc = spec
            .metric
            .as_ref()
            .map_or(at, |m| (m.referenced.line(), m.referenced.column()));
        return Err(
            InputError::new(file, format!("unknown sweep metric `{metric}`"))
                .at(loc.0, loc.1)
                .help(format!("use one of: {}", metric::METRIC_HELP)),
        );
    }
    for (path, values) in &spec.grid {
        let loc = (values.referenced.line(), values.referenced.column());
        if values.value.is_empty() {
            return Err(
                InputError::new(file, format!("`sweep.grid.{path}` has no values"))
                    .at(loc.0, loc.1)
                    .help("list the values, e.g. `controller.kp: [200, 400, 800]`"),
            );
        }
        let mut parts: Vec<String> = values.value.iter().map(name_part).collect();
        parts.sort();
        if let Some(pair) = parts.windows(2).find(|p| p[0] == p[1]) {
            return Err(InputError::new(
                file,
                format!(
                    "`sweep.grid.{path}` lists `{}` twice (variant names would clash)",
                    pair[0]
                ),
            )
            .at(loc.0, loc.1)
            .help("list each value once"));
        }
    }
    let grid_paths: Vec<&String> = spec.grid.keys().collect();
    let grid: Vec<(String, String, Vec<Value>)> = grid_paths
        .iter()
        .zip(short_names(&grid_paths))
        .map(|(path, short)| ((*path).clone(), short, spec.grid[*path].value.clone()))
        .collect();
    let random = match &spec.random {
        None => None,
        Some(random) => {
            let r = &random.value;
            if r.count == 0 || r.params.is_empty() {
                return Err(InputError::new(file, "`sweep.random` needs `count` ≥ 1 and at least one entry in `params`")
                    .at(random.referenced.line(), random.referenced.column())
                    .help("e.g. `random: {count: 100, seed: 1, params: {controller.kp: {uniform: [200, 800]}}}`"));
            }
            for (path, d) in &r.params {
                let (Distribution::Uniform([a, b]) | Distribution::Normal([a, b])) = d.value;
                let ok = a.is_finite()
                    && b.is_finite()
                    && match d.value {
                        Distribution::Uniform(_) => a <= b,
                        Distribution::Normal(_) => b >= 0.0,
                    };
                if !ok {
                    return Err(InputError::new(
                        file,
                        format!(
                            "`sweep.random.params.{path}`: {:?} is not a valid distribution",
                            d.value
                        ),
                    )
                    .at(d.referenced.line(), d.referenced.column())
                    .help("uniform: [lo, hi] with lo ≤ hi; normal: [mu, sigma] with sigma ≥ 0"));
                }
            }
            Some(RandomPlan {
                count: u64::from(r.count),
                seed: r.seed,
                distributions: r.params.iter().map(|(p, d)| (p.clone(), d.value)).collect(),
            })
        }
    };
    // Each swept path names a plot, sweep-<name>-<path>.svg (one '_' per unsafe character).
    let random_paths = spec.random.iter().flat_map(|r| r.value.params.keys());
    for path in spec.grid.keys().chain(random_paths) {
        let file_name_bytes =
            "sweep-".len() + base_name.len() + 1 + path.chars().count() + ".svg".len();
        if file_name_bytes > 255 {
            return Err(sweep_error(format!(
                "the plot of `{path}` would be named with {file_name_bytes} bytes, more than the 255-byte file-name limit"
            ))
            .help("give the scenario a shorter `name:`"));
        }
    }
    // The variant count, before any variant is made (a grid of 2^64 would wrap).
    let variants = grid
        .iter()
        .try_fold(random.as_ref().map_or(1, |r| r.count), |n, g| {
            n.checked_mul(g.2.len() as u64)
        })
        .filter(|&n| n <= MAX_RUNS);
    if variants.is_none() {
        let sizes: Vec<String> = grid
            .iter()
            .map(|g| g.2.len().to_string())
            .chain(random.as_ref().map(|r| r.count.to_string()))
            .collect();
        return Err(sweep_error(format!(
            "the sweep has {} variants, more than the limit of {MAX_RUNS}",
            sizes.join(" × ")
        ))
        .help("list fewer grid values or fewer random draws, or split the sweep over several files (scenarios/README.md, \"Limits\")"));
    }
    let seed_swept = spec.grid.contains_key("seed")
        || spec
            .random
            .as_ref()
            .is_some_and(|r| r.value.params.contains_key("seed"));
    let width = random
        .as_ref()
        .map_or(0, |r| r.count.saturating_sub(1).to_string().len())
        .max(4);
    let mut plan = SweepPlan {
        source: Arc::new(Source {
            file: file.to_path_buf(),
            text: text.to_string(),
            tree: Some(tree),
            sweep_at: at,
        }),
        base_name: base_name.to_string(),
        metric,
        grid,
        random,
        seed_swept,
        width,
        cost: 0.0,
    };
    // Every variant, on the current rayon pool; the error of the first variant that fails
    // (in variant order) is the one reported, as if they were checked one after the other.
    use rayon::prelude::*;
    plan.cost = (0..plan.len())
        .into_par_iter()
        .map(|index| {
            let item = plan.item(index);
            if let Err(message) = scenario::check_name_length(&item.name) {
                return Err((
                    index,
                    sweep_error(format!("variant {}: {message}", index + 1)).help(format!(
                        "give the scenario a shorter `name:` or sweep fewer or shorter values (variant names join them; at most {} bytes)",
                        scenario::MAX_NAME_BYTES
                    )),
                ));
            }
            item.materialize()
                .map(|s| cost_of(&s))
                .map_err(|e| (index, e))
        })
        .reduce(
            || Ok(0.0),
            |a, b| match (a, b) {
                (Ok(a), Ok(b)) => Ok(f64::max(a, b)),
                (Err(e), Ok(_)) | (Ok(_), Err(e)) => Err(e),
                (Err(a), Err(b)) => Err(if a.0 <= b.0 { a } else { b }),
            },
        )
        .map_err(|(_, e)| e)?;
    Ok(plan)
}

/// The most runs a batch (and so a sweep) may have (scenarios/README.md, "Limits").
pub const MAX_RUNS: u64 = 1_000_000;

/// One file of a batch: a scenario, or a sweep.
#[derive(Debug)]
enum PlanEntry {
    Single(RunItem),
    Sweep(SweepPlan),
}

impl PlanEntry {
    fn name(&self) -> &str {
        match self {
            PlanEntry::Single(item) => &item.name,
            PlanEntry::Sweep(sweep) => &sweep.base_name,
        }
    }

    fn file(&self) -> &Path {
        match self {
            PlanEntry::Single(item) => &item.source.file,
            PlanEntry::Sweep(sweep) => &sweep.source.file,
        }
    }

    fn len(&self) -> u64 {
        match self {
            PlanEntry::Single(_) => 1,
            PlanEntry::Sweep(sweep) => sweep.len(),
        }
    }
}

/// The runs of a batch in their order: files by scenario name, a sweep's variants in the
/// order of its expansion (grid odometer, then draws). Run `i` is made on demand by
/// [`Plan::item`], so a plan holds one entry per file, however many variants it has.
#[derive(Debug)]
pub struct Plan {
    entries: Vec<PlanEntry>,
    /// Index of each entry's first run.
    starts: Vec<u64>,
    len: u64,
}

impl Plan {
    /// Number of runs.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether the plan has no runs (an empty shard).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Run `index` (0-based, `< len()`).
    pub fn item(&self, index: u64) -> RunItem {
        let entry = self.starts.partition_point(|&s| s <= index) - 1;
        match &self.entries[entry] {
            PlanEntry::Single(item) => item.clone(),
            PlanEntry::Sweep(sweep) => sweep.item(index - self.starts[entry]),
        }
    }
}

/// The order of runs in summary.json and for `--shard`: by scenario (or sweep) name, then
/// by variant index (what [`Plan`] gives, recovered from a summary entry).
pub fn run_order_key(name: &str, variant: Option<&VariantInfo>) -> (String, u64) {
    match variant {
        Some(v) => (v.sweep.clone(), v.index),
        None => (name.to_string(), 0),
    }
}

/// Reads every scenario file and plans its runs (every sweep variant is checked), or returns
/// every error found. The files (and a sweep's variants) are checked in parallel on the
/// current rayon pool: checking a reference visits every one of its samples.
pub fn plan(files: &[PathBuf]) -> Result<Plan, Vec<InputError>> {
    use rayon::prelude::*;
    // A panic while checking one file is that file's error, not the process's.
    let planned: Vec<Result<PlanEntry, InputError>> = files
        .par_iter()
        .map(|file| {
            std::panic::catch_unwind(|| plan_file(file)).unwrap_or_else(|panic| {
                Err(InputError::new(
                    file,
                    format!(
                        "internal error (panic) while checking the scenario: {}",
                        crate::error::panic_message(&*panic)
                    ),
                )
                .help("this is a bug in stewart-run: please report it with the file"))
            })
        })
        .collect();
    let mut entries = Vec::new();
    let mut errors = Vec::new();
    for entry in planned {
        match entry {
            Ok(entry) => entries.push(entry),
            Err(e) => errors.push(e),
        }
    }
    entries.sort_by(|a, b| a.name().cmp(b.name()));
    for (i, entry) in entries.iter().enumerate() {
        let clash = entries.iter().enumerate().find(|(j, other)| {
            let variant_prefix = || match entry {
                PlanEntry::Sweep(s) => other.name().starts_with(&format!("{}__", s.base_name)),
                PlanEntry::Single(_) => false,
            };
            *j != i && ((other.name() == entry.name() && *j < i) || variant_prefix())
        });
        if let Some((_, other)) = clash {
            errors.push(
                InputError::new(
                    other.file(),
                    format!(
                        "scenario name `{}` is also used by {} (or by one of its sweep variants)",
                        other.name(),
                        entry.file().display()
                    ),
                )
                .help("give one of them another `name:` (it names <out>/<name>.mcap)"),
            );
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let mut starts = Vec::with_capacity(entries.len());
    let mut len: u64 = 0;
    for entry in &entries {
        starts.push(len);
        len = match len.checked_add(entry.len()).filter(|&n| n <= MAX_RUNS) {
            Some(len) => len,
            None => {
                return Err(vec![InputError::new(
                    entry.file(),
                    format!("the batch has more than {MAX_RUNS} runs with this file"),
                )
                .help("run the files in several batches (each with its own --out)")]);
            }
        };
    }
    Ok(Plan {
        entries,
        starts,
        len,
    })
}

fn plan_file(file: &Path) -> Result<PlanEntry, InputError> {
    let text = crate::input_file::read_text(
        file,
        crate::input_file::MAX_SCENARIO_BYTES,
        "a scenario file",
    )
    .map_err(|e| {
        InputError::new(file, format!("cannot read the scenario: {e}"))
            .help(scenario::read_help(&e))
    })?;
    #[derive(serde::Deserialize)]
    struct SweepOnly {
        name: Option<String>,
        sweep: Option<serde_saphyr::Spanned<SweepSpec>>,
    }
    // A file that does not even parse gets the full scenario error (with its position).
    let head: Option<SweepOnly> =
        serde_saphyr::from_str_with_options(&text, scenario::yaml_options()).ok();
    match head {
        Some(SweepOnly {
            name,
            sweep: Some(sweep),
        }) => {
            // Check the scenario itself (everything but the sweep) first, for its own errors.
            let base = scenario_without_sweep(file, &text)?;
            let base_name = name.unwrap_or(base.name);
            expand(file, &text, &sweep, &base_name).map(PlanEntry::Sweep)
        }
        _ => {
            let scenario = scenario::load_text(file, &text)?;
            Ok(PlanEntry::Single(RunItem {
                name: scenario.name.clone(),
                cost: cost_of(&scenario),
                source: Arc::new(Source {
                    file: file.to_path_buf(),
                    text,
                    tree: None,
                    sweep_at: (1, 1),
                }),
                resolved: Some(Arc::new(scenario)),
                variant: None,
            }))
        }
    }
}

/// The scenario with its `sweep:` removed, resolved (errors keep their file positions: the
/// sweep lines are blanked, not removed).
fn scenario_without_sweep(file: &Path, text: &str) -> Result<Scenario, InputError> {
    let mut out = String::with_capacity(text.len());
    let mut in_sweep = false;
    for line in text.lines() {
        let top_level = !line.starts_with([' ', '\t', '#']) && !line.trim().is_empty();
        if top_level {
            in_sweep = line.starts_with("sweep:");
        }
        if !in_sweep {
            out.push_str(line);
        }
        out.push('\n');
    }
    scenario::load_text(file, &out)
}
