//! Sweeps (scenario key `sweep:`): one scenario file expands into variants over a grid and/or
//! random draws of any scenario value by dotted path (`controller.kp`, `model.integrator`,
//! `model.plant_step_s`, `model.params.motor.resistance_ohm`, `seed`, …). Variants are named
//! deterministically (`<name>__kp=400,ki=0` for grid points, `<name>__0007` for draws) and
//! resolved one at a time when they run, so a sweep of 10 000 variants holds 10 000 small
//! [`RunItem`]s, not 10 000 scenarios. [`aggregate`] turns their reports into the
//! `sweeps` section of summary.json.

pub mod aggregate;
pub mod schema;

use crate::error::InputError;
use crate::fault::rng::{derived_seed, Rng, Stream};
use crate::scenario::{self, Scenario};
use schema::{Distribution, SweepSpec};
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
    pub fn materialize(&self) -> Result<Scenario, InputError> {
        let source = &self.source;
        let Some(tree) = &source.tree else {
            return scenario::load_text(&source.file, &source.text);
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
        if let Some(variant) = &self.variant {
            if let Some(seed) = variant.params.get("seed").and_then(Value::as_u64) {
                resolved.seed = seed;
            }
        }
        Ok(resolved)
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

fn draw(rng: &mut Rng, distribution: Distribution) -> f64 {
    match distribution {
        Distribution::Uniform([lo, hi]) => lo + (hi - lo) * rng.uniform(),
        Distribution::Normal([mu, sigma]) => mu + sigma * rng.standard_normal(),
    }
}

fn number(value: f64) -> Value {
    serde_json::Number::from_f64(value).map_or(Value::Null, Value::Number)
}

/// One random draw: the drawn values by path, and the fault seed of the variant.
type Draw = (Vec<(String, Value)>, u64);

/// Expands one sweep into its variants (checking each one).
fn expand(
    file: &Path,
    text: &str,
    sweep_spec: &serde_saphyr::Spanned<SweepSpec>,
    base_name: &str,
) -> Result<Vec<RunItem>, InputError> {
    let at = (sweep_spec.referenced.line(), sweep_spec.referenced.column());
    let spec = &sweep_spec.value;
    let sweep_error = |message: String| InputError::new(file, message).at(at.0, at.1);
    let mut tree: Value = serde_saphyr::from_str(text)
        .map_err(|e| sweep_error(format!("cannot read the scenario as a tree: {e}")))?;
    if let Value::Object(map) = &mut tree {
        map.remove("sweep");
    }
    let metric = spec
        .metric
        .as_ref()
        .map_or(DEFAULT_METRIC.to_string(), |m| m.value.clone());
    if !aggregate::is_known_metric(&metric) {
        let loc = spec
            .metric
            .as_ref()
            .map_or(at, |m| (m.referenced.line(), m.referenced.column()));
        return Err(
            InputError::new(file, format!("unknown sweep metric `{metric}`"))
                .at(loc.0, loc.1)
                .help(format!("use one of: {}", aggregate::METRIC_HELP)),
        );
    }
    for (path, values) in &spec.grid {
        if values.value.is_empty() {
            return Err(
                InputError::new(file, format!("`sweep.grid.{path}` has no values"))
                    .at(values.referenced.line(), values.referenced.column())
                    .help("list the values, e.g. `controller.kp: [200, 400, 800]`"),
            );
        }
    }
    // Grid points in odometer order over the sorted paths (the last path varies fastest).
    let grid_paths: Vec<&String> = spec.grid.keys().collect();
    let grid_short = short_names(&grid_paths);
    let mut points: Vec<Vec<(String, Value)>> = vec![vec![]];
    for path in &grid_paths {
        let values = &spec.grid[*path].value;
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(((*path).clone(), v.clone()));
                    q
                })
            })
            .collect();
    }
    let draws: Vec<Draw> = match &spec.random {
        None => vec![],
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
            let mut rng = Rng::new(r.seed, Stream::SweepDraws);
            (0..u64::from(r.count))
                .map(|i| {
                    let values = r
                        .params
                        .iter()
                        .map(|(p, d)| (p.clone(), number(draw(&mut rng, d.value))))
                        .collect();
                    (values, derived_seed(r.seed, i))
                })
                .collect()
        }
    };
    let width = draws.len().saturating_sub(1).to_string().len().max(4);
    let source = Arc::new(Source {
        file: file.to_path_buf(),
        text: text.to_string(),
        tree: Some(tree),
        sweep_at: at,
    });
    let mut items = Vec::new();
    let draw_list: Vec<Option<&Draw>> = if draws.is_empty() {
        vec![None]
    } else {
        draws.iter().map(Some).collect()
    };
    for point in &points {
        for (d, draw) in draw_list.iter().enumerate() {
            let mut name = base_name.to_string();
            if !point.is_empty() {
                let parts: Vec<String> = point
                    .iter()
                    .zip(&grid_short)
                    .map(|((_, v), short)| format!("{short}={}", name_part(v)))
                    .collect();
                name = format!("{name}__{}", parts.join(","));
            }
            let mut assignments = point.clone();
            if let Some((values, seed)) = draw {
                name = format!("{name}__{d:0width$}");
                assignments.extend(values.iter().cloned());
                // Each draw is its own Monte Carlo sample of the random faults too.
                if !spec.grid.contains_key("seed") && !values.iter().any(|(p, _)| p == "seed") {
                    assignments.push(("seed".to_string(), Value::from(*seed)));
                }
            }
            let index = items.len() as u64;
            let mut item = RunItem {
                name,
                source: Arc::clone(&source),
                variant: Some(VariantInfo {
                    sweep: base_name.to_string(),
                    index,
                    params: assignments.into_iter().collect(),
                    metric: metric.clone(),
                }),
                cost: 0.0,
            };
            item.cost = cost_of(&item.materialize()?);
            items.push(item);
        }
    }
    Ok(items)
}

/// Reads every scenario file and expands sweeps; returns the runs sorted by name (the order of
/// `--shard` and of summary.json), or every error found.
pub fn plan(files: &[PathBuf]) -> Result<Vec<RunItem>, Vec<InputError>> {
    let mut items = Vec::new();
    let mut errors = Vec::new();
    for file in files {
        match plan_file(file) {
            Ok(mut more) => items.append(&mut more),
            Err(e) => errors.push(e),
        }
    }
    items.sort_by(|a, b| a.name.cmp(&b.name));
    for pair in items.windows(2) {
        if pair[0].name == pair[1].name {
            errors.push(
                InputError::new(
                    &pair[1].source.file,
                    format!(
                        "scenario name `{}` is also used by {}",
                        pair[1].name,
                        pair[0].source.file.display()
                    ),
                )
                .help("give one of them another `name:` (it names <out>/<name>.mcap)"),
            );
        }
    }
    if errors.is_empty() {
        Ok(items)
    } else {
        Err(errors)
    }
}

fn plan_file(file: &Path) -> Result<Vec<RunItem>, InputError> {
    let text = std::fs::read_to_string(file).map_err(|e| {
        InputError::new(file, format!("cannot read the scenario: {e}"))
            .help("check the path; scenarios are YAML files such as scenarios/fig4.yaml")
    })?;
    #[derive(serde::Deserialize)]
    struct SweepOnly {
        name: Option<String>,
        sweep: Option<serde_saphyr::Spanned<SweepSpec>>,
    }
    // A file that does not even parse gets the full scenario error (with its position).
    let head: Option<SweepOnly> = serde_saphyr::from_str(&text).ok();
    match head {
        Some(SweepOnly {
            name,
            sweep: Some(sweep),
        }) => {
            // Check the scenario itself (everything but the sweep) first, for its own errors.
            let base = scenario_without_sweep(file, &text)?;
            let base_name = name.unwrap_or(base.name);
            expand(file, &text, &sweep, &base_name)
        }
        _ => {
            let scenario = scenario::load_text(file, &text)?;
            Ok(vec![RunItem {
                name: scenario.name.clone(),
                cost: cost_of(&scenario),
                source: Arc::new(Source {
                    file: file.to_path_buf(),
                    text,
                    tree: None,
                    sweep_at: (1, 1),
                }),
                variant: None,
            }])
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
