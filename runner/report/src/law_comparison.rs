//! The cross-law comparison: scenarios of a batch that declare the same `compare: <task>` run
//! one task (the same reference, duration, initial state and plant) with different control
//! laws; per task, one table of their tracking error, settling time, peak current, energy in
//! and the controller's compute time per update, ranked by tracking error.
//!
//! The rows are built from the scenarios' summary.json entries (`compare`, `metrics`,
//! `timing`), so `stewart-run`, `--stream-summary` and `stewart-run merge` compute the same
//! table from the same numbers. Compute time is the `compute_time_us` of each Command
//! (PROTOCOL.md): the firmware measures it with its clock; on `sim` that clock reads 0 by
//! design, so the column says so instead of showing zeros.

use super::svg_plot::xml_escape as esc;
use super::ScenarioReport;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
pub use stewart_exec::run_report::ComparedLaw;
use stewart_scenario::error::InputError;
use stewart_scenario::format::sig4;
use stewart_scenario::scenario::Scenario;

/// Median and largest compute time of the controller's updates, s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComputeTime {
    pub median: f64,
    pub max: f64,
}

/// One law's row of a task table. Error figures are the worst leg's or axis's; a figure is
/// `null` when the run has no metrics (it did not run) or the value is not finite.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LawRow {
    /// 1 = smallest RMS leg error; runs without one rank last.
    pub rank: usize,
    pub scenario: String,
    pub law: String,
    pub verdict: String,
    /// Largest over the six legs of the RMS |reference leg − measured leg|, m.
    pub rms_error_leg_m: Option<f64>,
    /// Largest over the six legs of max |reference leg − measured leg|, m.
    pub max_error_leg_m: Option<f64>,
    /// Largest RMS pose error of x, y, z (m) and of roll, pitch, yaw (rad).
    pub rms_error_position_m: Option<f64>,
    pub rms_error_orientation_rad: Option<f64>,
    /// The axes whose reference steps (empty for a trajectory without a net change).
    pub stepped_axes: Vec<String>,
    /// The longest 2 % settling time of the stepped axes; `null` without a step or when an
    /// axis never settled (then `stepped_axes` is not empty).
    pub settling_time_s: Option<f64>,
    pub peak_current_a: Option<f64>,
    pub energy_in_j: Option<f64>,
    /// `null` on `sim`, whose controller clock reads 0 by design.
    pub compute_time_s: Option<ComputeTime>,
}

/// The table of one task.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskComparison {
    pub task: String,
    /// The batch's target (`sim`, `qemu`, `serial:<port>`).
    pub target: String,
    pub rows: Vec<LawRow>,
}

/// The parts of a summary.json scenario entry the comparison reads.
#[derive(Deserialize)]
struct Entry {
    name: String,
    verdict: String,
    target: String,
    compare: Option<ComparedLaw>,
    metrics: Option<EntryMetrics>,
    timing: Option<EntryTiming>,
}

#[derive(Deserialize)]
struct EntryMetrics {
    rms_error_pose: [Option<f64>; 6],
    rms_error_leg_m: [Option<f64>; 6],
    max_error_leg_m: [Option<f64>; 6],
    settling_time_s: BTreeMap<String, Option<f64>>,
    peak_current_a: Option<f64>,
    energy_in_j: Option<f64>,
}

#[derive(Deserialize)]
struct EntryTiming {
    compute_s: Option<ComputeTime>,
}

/// The largest of finite values; `None` if any is missing.
fn worst(values: &[Option<f64>]) -> Option<f64> {
    values
        .iter()
        .map(|v| v.filter(|x| x.is_finite()))
        .try_fold(f64::NEG_INFINITY, |m, v| v.map(|x| m.max(x)))
        .filter(|m| m.is_finite())
}

fn row(entry: Entry, law: String) -> LawRow {
    let measured = entry.target != "sim";
    let metrics = entry.metrics;
    let stepped_axes: Vec<String> = metrics
        .as_ref()
        .map(|m| m.settling_time_s.keys().cloned().collect())
        .unwrap_or_default();
    let settling: Vec<Option<f64>> = metrics
        .as_ref()
        .map(|m| m.settling_time_s.values().copied().collect())
        .unwrap_or_default();
    LawRow {
        rank: 0,
        scenario: entry.name,
        law,
        verdict: entry.verdict,
        rms_error_leg_m: metrics.as_ref().and_then(|m| worst(&m.rms_error_leg_m)),
        max_error_leg_m: metrics.as_ref().and_then(|m| worst(&m.max_error_leg_m)),
        rms_error_position_m: metrics.as_ref().and_then(|m| worst(&m.rms_error_pose[..3])),
        rms_error_orientation_rad: metrics.as_ref().and_then(|m| worst(&m.rms_error_pose[3..])),
        settling_time_s: if settling.is_empty() {
            None
        } else {
            worst(&settling)
        },
        stepped_axes,
        peak_current_a: metrics
            .as_ref()
            .and_then(|m| m.peak_current_a)
            .filter(|v| v.is_finite()),
        energy_in_j: metrics
            .as_ref()
            .and_then(|m| m.energy_in_j)
            .filter(|v| v.is_finite()),
        compute_time_s: entry.timing.and_then(|t| t.compute_s).filter(|_| measured),
    }
}

/// The tables of the tasks in `entries` (summary.json scenario entries), tasks by name, rows
/// by rank. Entries without `compare` are ignored; a task with one run is a table of one row.
pub fn from_summary_entries<'a>(
    entries: impl IntoIterator<Item = &'a serde_json::Value>,
) -> Vec<TaskComparison> {
    let mut tasks: BTreeMap<String, TaskComparison> = BTreeMap::new();
    for value in entries {
        let Ok(entry) = Entry::deserialize(value) else {
            continue;
        };
        let Some(compare) = entry.compare.clone() else {
            continue;
        };
        let task = tasks
            .entry(compare.task.clone())
            .or_insert_with(|| TaskComparison {
                task: compare.task,
                target: entry.target.clone(),
                rows: vec![],
            });
        task.rows.push(row(entry, compare.law));
    }
    let mut tasks: Vec<TaskComparison> = tasks.into_values().collect();
    for task in &mut tasks {
        task.rows.sort_by(|a, b| {
            let key = |r: &LawRow| r.rms_error_leg_m.unwrap_or(f64::INFINITY);
            key(a)
                .total_cmp(&key(b))
                .then_with(|| a.scenario.cmp(&b.scenario))
        });
        for (i, row) in task.rows.iter_mut().enumerate() {
            row.rank = i + 1;
        }
    }
    tasks
}

/// The tables of a batch's reports (through their summary.json entries).
pub fn of_reports(reports: &[ScenarioReport]) -> Vec<TaskComparison> {
    let entries: Vec<serde_json::Value> = reports
        .iter()
        .filter(|r| r.compare.is_some())
        .filter_map(|r| serde_json::to_value(r).ok())
        .collect();
    from_summary_entries(&entries)
}

/// Checks, before anything runs, that the scenarios of each `compare:` task share what makes
/// them one task: duration, initial pose and rate, the parameter set and the reference at
/// every millisecond. Each mismatch names both files and the field.
pub fn check_tasks(scenarios: &[std::sync::Arc<Scenario>]) -> Result<(), Vec<InputError>> {
    let mut first_of: BTreeMap<&str, &Scenario> = BTreeMap::new();
    let mut errors = Vec::new();
    for scenario in scenarios {
        let Some(compare) = &scenario.compare else {
            continue;
        };
        let Some(first) = first_of.get(compare.task.as_str()) else {
            first_of.insert(&compare.task, &**scenario);
            continue;
        };
        if let Some(what) = task_difference(first, scenario) {
            errors.push(
                InputError::new(
                    &scenario.file,
                    format!(
                        "`compare: {}`: {what} differs from {} ({}), which runs the same task",
                        compare.task,
                        first.file.display(),
                        first.name
                    ),
                )
                .at(compare.line, compare.column)
                .help("scenarios of one compare task differ only in `controller:` (and bounds); give this one its own task name or align it"),
            );
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// What makes `b` a different task from `a`, if anything.
fn task_difference(a: &Scenario, b: &Scenario) -> Option<String> {
    if a.duration_s != b.duration_s {
        return Some(format!(
            "`duration_s` ({} s against {} s)",
            b.duration_s, a.duration_s
        ));
    }
    if a.initial_pose != b.initial_pose || a.initial_pose_rate != b.initial_pose_rate {
        return Some("`initial`".to_string());
    }
    if a.params != b.params {
        return Some("the parameter set (`model.params`, `model.params_file`)".to_string());
    }
    let steps = (a.duration_s * 1e3).round() as u64;
    (0..=steps).find_map(|k| {
        let t_s = k as f64 * 1e-3;
        (a.reference.pose_at(t_s) != b.reference.pose_at(t_s))
            .then(|| format!("the reference (at t = {} s)", sig4(t_s)))
    })
}

/// A figure in a unit (`scale` from SI), or `—`.
fn figure(value: Option<f64>, scale: f64) -> String {
    value.map_or("—".to_string(), |v| sig4(v * scale))
}

fn settling_cell(row: &LawRow) -> String {
    match (row.settling_time_s, row.stepped_axes.is_empty()) {
        (_, true) => "— (no step)".to_string(),
        (Some(t), false) => format!("{} ({})", sig4(t * 1e3), row.stepped_axes.join(", ")),
        (None, false) => "not settled".to_string(),
    }
}

fn compute_cells(row: &LawRow, target: &str) -> [String; 2] {
    match row.compute_time_s {
        Some(c) => [sig4(c.median * 1e6), sig4(c.max * 1e6)],
        None if target == "sim" => ["—, sim".to_string(), "—, sim".to_string()],
        None => ["—".to_string(), "—".to_string()],
    }
}

const HEADERS: [&str; 13] = [
    "rank",
    "law",
    "scenario",
    "verdict",
    "RMS leg error [µm]",
    "max leg error [µm]",
    "RMS position error [µm]",
    "RMS orientation error [µrad]",
    "settling (2 %) [ms]",
    "peak current [A]",
    "energy in [J]",
    "compute median [µs]",
    "compute max [µs]",
];

/// The cells of a row, in [`HEADERS`] order.
fn cells(row: &LawRow, target: &str) -> [String; 13] {
    let [median, max] = compute_cells(row, target);
    [
        row.rank.to_string(),
        row.law.clone(),
        row.scenario.clone(),
        row.verdict.replace('_', " "),
        figure(row.rms_error_leg_m, 1e6),
        figure(row.max_error_leg_m, 1e6),
        figure(row.rms_error_position_m, 1e6),
        figure(row.rms_error_orientation_rad, 1e6),
        settling_cell(row),
        figure(row.peak_current_a, 1.0),
        figure(row.energy_in_j, 1.0),
        median,
        max,
    ]
}

const EXPLANATION: &str = "Scenarios with the same `compare:` task, ranked by RMS leg error (worst leg); errors are the worst leg's or axis's over the whole run. Compute time is the controller's own measurement per update (`compute_time_us` of each Command); on `sim` its clock reads 0 by design, on `qemu` it is QEMU's SysTick, which follows host time: emulation speed, not Cortex-M33 cycles.";

/// The `## Law comparison` section of report.md (empty without compare tasks).
pub fn markdown(tasks: &[TaskComparison]) -> String {
    let mut md = String::new();
    if tasks.is_empty() {
        return md;
    }
    let _ = writeln!(md, "## Law comparison\n\n{EXPLANATION}\n");
    for task in tasks {
        let _ = writeln!(md, "### Task `{}` (target {})\n", task.task, task.target);
        let _ = writeln!(md, "| {} |", HEADERS.join(" | "));
        let _ = writeln!(md, "|---:|---|---|---|{}", "---:|".repeat(9));
        for row in &task.rows {
            let cells = cells(row, &task.target).map(|c| c.replace('|', "\\|"));
            let _ = writeln!(md, "| {} |", cells.join(" | "));
        }
        md.push('\n');
    }
    md
}

/// The same section for report.html.
pub fn html(tasks: &[TaskComparison]) -> String {
    let mut html = String::new();
    if tasks.is_empty() {
        return html;
    }
    let _ = writeln!(
        html,
        "<h2 id=\"law-comparison\">Law comparison</h2>\n<p>{}</p>",
        esc(EXPLANATION)
    );
    for task in tasks {
        let _ = writeln!(
            html,
            "<h3 id=\"law-comparison-{0}\">Task <code>{0}</code> (target {1})</h3>",
            esc(&task.task),
            esc(&task.target)
        );
        let headers: String = HEADERS.iter().map(|h| format!("<th>{h}</th>")).collect();
        let _ = writeln!(
            html,
            "<table class=\"law-comparison\">\n<thead><tr>{headers}</tr></thead>\n<tbody>"
        );
        for row in &task.rows {
            let cells: String = cells(row, &task.target)
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let class = if i == 0 || i >= 4 {
                        " class=\"num\""
                    } else {
                        ""
                    };
                    format!("<td{class}>{}</td>", esc(c))
                })
                .collect();
            let _ = writeln!(html, "<tr>{cells}</tr>");
        }
        let _ = writeln!(html, "</tbody>\n</table>");
    }
    html
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn entry(name: &str, target: &str, rms_leg: f64, compute_us: f64) -> serde_json::Value {
        json!({
            "name": name,
            "verdict": "pass",
            "target": target,
            "compare": {"task": "t", "law": name},
            "metrics": {
                "rms_error_pose": [1e-6, 2e-6, 3e-6, 1e-5, 3e-5, 2e-5],
                "rms_error_leg_m": [rms_leg, rms_leg / 2.0, 0.0, 0.0, 0.0, 0.0],
                "max_error_leg_m": [4.0 * rms_leg, 0.0, 0.0, 0.0, 0.0, 0.0],
                "settling_time_s": {"z": 0.143, "roll": null},
                "peak_current_a": 4.5,
                "energy_in_j": 2.0
            },
            "timing": {"compute_s": {"median": compute_us * 1e-6, "p95": 0.0, "max": 2.0 * compute_us * 1e-6}}
        })
    }

    #[test]
    fn rows_take_the_worst_leg_and_axis_and_rank_by_rms_leg_error() {
        let entries = [
            entry("b", "qemu", 3e-4, 5.0),
            entry("a", "qemu", 1e-4, 2.0),
            json!({"name": "broken", "verdict": "error", "target": "qemu",
                   "compare": {"task": "t", "law": "pid"}, "metrics": null, "timing": null}),
            json!({"name": "other", "verdict": "pass", "target": "qemu", "metrics": null}),
        ];
        let tasks = from_summary_entries(&entries);
        assert_eq!(tasks.len(), 1);
        let names: Vec<&str> = tasks[0].rows.iter().map(|r| r.scenario.as_str()).collect();
        assert_eq!(names, ["a", "b", "broken"]);
        let a = &tasks[0].rows[0];
        assert_eq!(a.rank, 1);
        assert_eq!(a.rms_error_leg_m, Some(1e-4));
        assert_eq!(a.max_error_leg_m, Some(4e-4));
        assert_eq!(a.rms_error_position_m, Some(3e-6));
        assert_eq!(a.rms_error_orientation_rad, Some(3e-5));
        // roll never settled: the task's settling time is unknown, not z's.
        assert_eq!(a.settling_time_s, None);
        assert_eq!(a.stepped_axes, ["roll", "z"]);
        assert_eq!(settling_cell(a), "not settled");
        assert_eq!(
            a.compute_time_s,
            Some(ComputeTime {
                median: 2e-6,
                max: 4e-6
            })
        );
        assert_eq!(tasks[0].rows[2].rms_error_leg_m, None);
        assert_eq!(tasks[0].rows[2].rank, 3);
    }

    #[test]
    fn sim_shows_no_compute_time() {
        let tasks = from_summary_entries(&[entry("a", "sim", 1e-4, 0.0)]);
        let row = &tasks[0].rows[0];
        assert_eq!(row.compute_time_s, None);
        assert_eq!(compute_cells(row, "sim"), ["—, sim", "—, sim"]);
        let md = markdown(&tasks);
        assert!(md.contains("| 1 | a | a | pass | 100.0 | 400.0 | 3.000 | 30.00 | not settled | 4.500 | 2.000 | —, sim | —, sim |"), "{md}");
        assert!(html(&tasks).contains("<td class=\"num\">—, sim</td>"));
        assert!(markdown(&[]).is_empty() && html(&[]).is_empty());
    }
}
