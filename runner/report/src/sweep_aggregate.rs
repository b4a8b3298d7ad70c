//! The `sweeps` section of summary.json, computed from the scenario entries (so that
//! `stewart-run merge` recomputes it from merged shards exactly as a single run would), and a
//! markdown + SVG section for the report: pass rate, worst variant, the metric over each
//! swept parameter.

use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use stewart_exec::run_report::ScenarioReport;
use stewart_scenario::sweep::metric::metric_value;
use stewart_scenario::sweep::VariantInfo;

/// The worst variant of a sweep (largest metric).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Worst {
    pub variant: String,
    pub metric: String,
    pub value: f64,
}

/// The metric over one swept parameter: `[parameter value, metric]` per variant, sorted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    pub param: String,
    pub metric: String,
    pub points: Vec<[f64; 2]>,
}

/// One sweep in summary.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepAggregate {
    pub name: String,
    pub variants: usize,
    pub passed: usize,
    pub worst: Option<Worst>,
    pub series: Vec<Series>,
}

/// One variant's result, as aggregation needs it.
#[derive(Debug, Clone, Copy)]
pub struct VariantResult<'a> {
    pub name: &'a str,
    pub passed: bool,
    pub variant: &'a VariantInfo,
    /// The sweep metric of this run (None when the run has no metrics, e.g. an error).
    pub value: Option<f64>,
}

/// Aggregates variant results, added one at a time in run order, into one entry per sweep.
/// Holds per sweep its counts and worst variant, and per swept numeric parameter the
/// `[value, metric]` points of its plot (16 bytes per variant and parameter).
#[derive(Debug, Default)]
pub struct SweepAggregator {
    sweeps: BTreeMap<String, SweepAggregate>,
    series: BTreeMap<(String, String), Series>,
}

impl SweepAggregator {
    pub fn add(&mut self, result: VariantResult<'_>) {
        let variant = result.variant;
        let aggregate =
            self.sweeps
                .entry(variant.sweep.clone())
                .or_insert_with(|| SweepAggregate {
                    name: variant.sweep.clone(),
                    variants: 0,
                    passed: 0,
                    worst: None,
                    series: vec![],
                });
        aggregate.variants += 1;
        aggregate.passed += usize::from(result.passed);
        let Some(value) = result.value else { return };
        // Ties keep the first variant in run order.
        if aggregate.worst.as_ref().is_none_or(|w| value > w.value) {
            aggregate.worst = Some(Worst {
                variant: result.name.to_string(),
                metric: variant.metric.clone(),
                value,
            });
        }
        for (param, x) in &variant.params {
            let Some(x) = x.as_f64().filter(|_| param != "seed") else {
                continue;
            };
            self.series
                .entry((variant.sweep.clone(), param.clone()))
                .or_insert_with(|| Series {
                    param: param.clone(),
                    metric: variant.metric.clone(),
                    points: vec![],
                })
                .points
                .push([x, value]);
        }
    }

    /// One entry per sweep (by name), each series sorted by parameter value, then metric.
    pub fn finish(self) -> Vec<SweepAggregate> {
        let mut sweeps = self.sweeps;
        for ((sweep, _), mut s) in self.series {
            s.points
                .sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
            if let Some(aggregate) = sweeps.get_mut(&sweep) {
                aggregate.series.push(s);
            }
        }
        sweeps.into_values().collect()
    }
}

/// Aggregates variant results (given in run order) into one entry per sweep.
pub fn aggregate<'a>(results: impl IntoIterator<Item = VariantResult<'a>>) -> Vec<SweepAggregate> {
    let mut aggregator = SweepAggregator::default();
    for result in results {
        aggregator.add(result);
    }
    aggregator.finish()
}

fn file_safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// An SVG scatter plot of one series (metric over the swept parameter).
/// The sweep result of one report (None when it is not a sweep variant).
pub fn variant_result(report: &ScenarioReport) -> Option<VariantResult<'_>> {
    let variant = report.variant.as_ref()?;
    let value = report
        .metrics
        .as_ref()
        .and_then(|m| serde_json::to_value(m).ok())
        .and_then(|m| metric_value(&m, &variant.metric));
    Some(VariantResult {
        name: &report.name,
        passed: report.verdict.is_success(),
        variant,
        value,
    })
}

/// The `sweeps` aggregation of `reports`.
pub fn sweeps_of(reports: &[ScenarioReport]) -> Vec<SweepAggregate> {
    aggregate(reports.iter().filter_map(variant_result))
}

#[cfg(test)]
fn series_svg(series: &Series) -> String {
    let mut svg = Vec::new();
    write_series_svg(&mut svg, series).expect("writing to memory");
    String::from_utf8(svg).expect("the plot is text")
}

/// Writes the SVG scatter plot of one series, point by point (a series has a point per
/// variant).
pub fn write_series_svg(out: &mut impl std::io::Write, series: &Series) -> std::io::Result<()> {
    let (w, h, margin) = (480.0, 300.0, 50.0);
    let xs = series.points.iter().map(|p| p[0]);
    let ys = series.points.iter().map(|p| p[1]);
    let range = |it: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = it.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        if lo.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() {
            (lo - 0.5, lo + 0.5)
        } else {
            (0.0, 1.0)
        }
    };
    let (x0, x1) = range(&mut xs.into_iter());
    let (y0, y1) = range(&mut ys.into_iter());
    let px = |x: f64| margin + (x - x0) / (x1 - x0) * (w - 2.0 * margin);
    let py = |y: f64| h - margin - (y - y0) / (y1 - y0) * (h - 2.0 * margin);
    write!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="11">"#
    )?;
    write!(
        out,
        r#"<rect width="{w}" height="{h}" fill="white"/><rect x="{margin}" y="{margin}" width="{}" height="{}" fill="none" stroke="gray"/>"#,
        w - 2.0 * margin,
        h - 2.0 * margin
    )?;
    for p in &series.points {
        write!(
            out,
            r#"<circle cx="{:.2}" cy="{:.2}" r="3" fill="steelblue"/>"#,
            px(p[0]),
            py(p[1])
        )?;
    }
    write!(
        out,
        r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
        w / 2.0,
        h - 12.0,
        xml(&series.param)
    )?;
    write!(
        out,
        r#"<text x="12" y="{}" transform="rotate(-90 12 {})" text-anchor="middle">{}</text>"#,
        h / 2.0,
        h / 2.0,
        xml(&series.metric)
    )?;
    write!(
        out,
        r#"<text x="{margin}" y="{}">{x0:.4}</text><text x="{}" y="{}" text-anchor="end">{x1:.4}</text>"#,
        h - margin + 14.0,
        w - margin,
        h - margin + 14.0
    )?;
    write!(
        out,
        r#"<text x="{}" y="{}" text-anchor="end">{y0:.4e}</text><text x="{}" y="{}" text-anchor="end">{y1:.4e}</text>"#,
        margin - 4.0,
        h - margin,
        margin - 4.0,
        margin + 4.0
    )?;
    out.write_all(b"</svg>\n")
}

fn xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The report's sweep section: a markdown table per sweep (variants, pass rate, worst
/// variant) and one SVG plot per swept parameter. Returns the markdown and the SVG files as
/// `(file name, series)`; the markdown links the files by name (write them next to it).
pub fn sweep_section_markdown(sweeps: &[SweepAggregate]) -> (String, Vec<(String, &Series)>) {
    let mut md = String::new();
    let mut files = Vec::new();
    if sweeps.is_empty() {
        return (md, files);
    }
    md.push_str("## Sweeps\n\n| sweep | variants | passed | pass rate | worst variant | metric | worst value |\n|---|---:|---:|---:|---|---|---:|\n");
    for s in sweeps {
        let rate = if s.variants > 0 {
            100.0 * s.passed as f64 / s.variants as f64
        } else {
            0.0
        };
        let (variant, metric, value) = match &s.worst {
            Some(w) => (
                w.variant.as_str(),
                w.metric.as_str(),
                format!("{:.6e}", w.value),
            ),
            None => ("–", "–", "–".to_string()),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {rate:.1} % | {variant} | {metric} | {value} |",
            s.name, s.variants, s.passed
        );
    }
    md.push('\n');
    for s in sweeps {
        for series in &s.series {
            let file = format!(
                "sweep-{}-{}.svg",
                file_safe(&s.name),
                file_safe(&series.param)
            );
            let _ = writeln!(
                md,
                "![{} over {} ({})]({file})\n",
                series.metric, series.param, s.name
            );
            files.push((file, series));
        }
    }
    (md, files)
}

/// Writes `<out>/sweeps.md` and its SVG plots (nothing when there are no sweeps).
pub fn write_report_section(
    out: &std::path::Path,
    sweeps: &[SweepAggregate],
) -> std::io::Result<()> {
    if sweeps.is_empty() {
        return Ok(());
    }
    let (markdown, files) = sweep_section_markdown(sweeps);
    stewart_scenario::atomic_file::write(&out.join("sweeps.md"), markdown)?;
    for (name, series) in files {
        stewart_scenario::atomic_file::write_with(&out.join(name), |file| {
            write_series_svg(file, series)
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn variant(kp: f64) -> VariantInfo {
        VariantInfo {
            sweep: "s".to_string(),
            index: 0,
            params: [
                ("controller.kp".to_string(), json!(kp)),
                ("seed".to_string(), json!(3)),
            ]
            .into(),
            metric: "max_error_pose.z".to_string(),
        }
    }

    #[test]
    fn aggregate_counts_passes_finds_the_worst_and_sorts_the_series() {
        let variants = [variant(100.0), variant(200.0), variant(400.0)];
        let results = [
            VariantResult {
                name: "s__kp=100",
                passed: false,
                variant: &variants[0],
                value: Some(0.009),
            },
            VariantResult {
                name: "s__kp=200",
                passed: true,
                variant: &variants[1],
                value: Some(0.004),
            },
            VariantResult {
                name: "s__kp=400",
                passed: true,
                variant: &variants[2],
                value: Some(0.002),
            },
        ];
        let sweeps = aggregate(results);
        assert_eq!(sweeps.len(), 1);
        let s = &sweeps[0];
        assert_eq!((s.variants, s.passed), (3, 2));
        let worst = s.worst.as_ref().unwrap();
        assert_eq!((worst.variant.as_str(), worst.value), ("s__kp=100", 0.009));
        assert_eq!(s.series.len(), 1, "the seed is not a series");
        assert_eq!(
            s.series[0].points,
            vec![[100.0, 0.009], [200.0, 0.004], [400.0, 0.002]]
        );
        let (md, files) = sweep_section_markdown(&sweeps);
        assert!(md.contains("| s | 3 | 2 | 66.7 % | s__kp=100 |"), "{md}");
        assert_eq!(files.len(), 1);
        assert_eq!(series_svg(files[0].1).matches("<circle").count(), 3);
    }
}
