//! Signal-level regression: a whole recorded signal against a stored reference trace (CSV
//! `t_s,<signal>` under `reports/traces/`) within a tolerance band, allowing a time lag.
//!
//! For every shift τ in `[−max_lag_s, +max_lag_s]` (in steps of the run's sample period) the
//! deviation is `max_i |y(t_i) − r(t_i − τ)|` over the samples where `t_i − τ` lies inside the
//! reference, with `r` interpolated linearly. The best shift is the one with the smallest
//! deviation; the comparison passes when that deviation is within the tolerance.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use stewart_scenario::format::sig4;

/// Largest number of rows written to a reference trace (uniformly subsampled beyond that;
/// the comparison interpolates between rows).
pub const MAX_REFERENCE_ROWS: usize = 5000;

/// Outcome of one trace comparison.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TraceDeviation {
    /// The best shift, s (positive: the run lags the reference).
    pub lag_s: f64,
    /// Max |run − reference| at the best shift, in the signal's unit.
    pub max_deviation: f64,
    /// Run time at which that maximum occurs, s.
    pub at_t_s: f64,
    /// Samples compared at the best shift.
    pub compared_samples: usize,
}

/// Linear interpolation of `reference` (sorted by t) at `t`; `None` outside its time span.
fn interpolate(reference: &[(f64, f64)], t: f64) -> Option<f64> {
    let (first, last) = (reference.first()?, reference.last()?);
    if t < first.0 - 1e-12 || t > last.0 + 1e-12 {
        return None;
    }
    let i = reference.partition_point(|p| p.0 < t);
    if i == 0 {
        return Some(first.1);
    }
    if i >= reference.len() {
        return Some(last.1);
    }
    let (a, b) = (reference[i - 1], reference[i]);
    if b.0 <= a.0 {
        return Some(b.1);
    }
    Some(a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0))
}

fn deviation_at(run: &[(f64, f64)], reference: &[(f64, f64)], lag_s: f64) -> TraceDeviation {
    let mut worst = TraceDeviation {
        lag_s,
        max_deviation: 0.0,
        at_t_s: 0.0,
        compared_samples: 0,
    };
    for &(t, y) in run {
        if let Some(r) = interpolate(reference, t - lag_s) {
            worst.compared_samples += 1;
            let d = (y - r).abs();
            if d > worst.max_deviation || !d.is_finite() {
                worst.max_deviation = if d.is_finite() { d } else { f64::INFINITY };
                worst.at_t_s = t;
            }
        }
    }
    worst
}

/// Compares `run` with `reference` allowing `|lag| ≤ max_lag_s`. `None` when no sample
/// overlaps at any shift.
pub fn compare(
    run: &[(f64, f64)],
    reference: &[(f64, f64)],
    max_lag_s: f64,
) -> Option<TraceDeviation> {
    let period_s = run
        .windows(2)
        .map(|w| w[1].0 - w[0].0)
        .find(|dt| *dt > 0.0)
        .unwrap_or(max_lag_s.max(1e-3));
    let steps = (max_lag_s.max(0.0) / period_s).round() as i64;
    (-steps..=steps)
        .map(|k| deviation_at(run, reference, k as f64 * period_s))
        .filter(|d| d.compared_samples > 0)
        // Smallest deviation; among equals the smallest |lag| (deterministic order).
        .min_by(|a, b| {
            a.max_deviation
                .total_cmp(&b.max_deviation)
                .then(a.lag_s.abs().total_cmp(&b.lag_s.abs()))
                .then(a.lag_s.total_cmp(&b.lag_s))
        })
}

/// One line for reports: `max |Δ| = … at t = … s (best lag … s, tolerance …)`.
pub fn describe(d: &TraceDeviation, unit: &str, tolerance: f64) -> String {
    format!(
        "max |Δ| = {} {unit} at t = {} s (best lag {} s, tolerance {} {unit}, {} samples)",
        sig4(d.max_deviation),
        sig4(d.at_t_s),
        sig4(d.lag_s),
        sig4(tolerance),
        d.compared_samples
    )
}

/// A reference trace CSV that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum TraceCsvError {
    #[error("{}: cannot read the reference trace: {source}{}", path.display(), stewart_scenario::input_file::help_if_missing(source, " (create it with --update-baseline)"))]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}:{line}: expected `t_s,value` (two numbers), got `{text}`", path.display())]
    Row {
        path: PathBuf,
        line: usize,
        text: String,
    },
    #[error("{}: times must not decrease (regenerate it with --update-baseline)", path.display())]
    Decreasing { path: PathBuf },
}

/// Reads a reference trace CSV (`t_s,<signal>` header, then rows). Errors name the file and
/// line.
pub fn read_csv(path: &Path) -> Result<Vec<(f64, f64)>, TraceCsvError> {
    let text = stewart_scenario::input_file::read_text(
        path,
        stewart_scenario::input_file::MAX_CSV_BYTES,
        "a reference trace",
    )
    .map_err(|source| TraceCsvError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let mut rows = Vec::new();
    for (index, line) in text.lines().enumerate().skip(1) {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let parse = |field: Option<&str>| field.and_then(|f| f.trim().parse::<f64>().ok());
        let mut fields = line.split(',');
        match (parse(fields.next()), parse(fields.next())) {
            (Some(t), Some(v)) => rows.push((t, v)),
            _ => {
                return Err(TraceCsvError::Row {
                    path: path.to_path_buf(),
                    line: index + 1,
                    text: line.to_string(),
                })
            }
        }
    }
    if rows.windows(2).any(|w| w[1].0 < w[0].0) {
        return Err(TraceCsvError::Decreasing {
            path: path.to_path_buf(),
        });
    }
    Ok(rows)
}

/// The CSV text of a reference trace, subsampled to at most [`MAX_REFERENCE_ROWS`] rows
/// (always keeping the last one). Values are written with full round-trip precision.
pub fn csv_text(signal: &str, series: &[(f64, f64)]) -> String {
    let stride = series.len().div_ceil(MAX_REFERENCE_ROWS).max(1);
    let mut text = format!("t_s,{signal}\n");
    let last = series.len().saturating_sub(1);
    for (i, (t, v)) in series.iter().enumerate() {
        if i % stride == 0 || i == last {
            let _ = writeln!(text, "{t:?},{v:?}");
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(shift_s: f64, offset: f64) -> Vec<(f64, f64)> {
        (0..=1000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (
                    t,
                    (2.0 * std::f64::consts::PI * 2.0 * (t - shift_s)).sin() + offset,
                )
            })
            .collect()
    }

    #[test]
    fn a_shifted_copy_is_matched_at_its_shift() {
        let reference = sine(0.0, 0.0);
        let run = sine(0.003, 0.0);
        let d = compare(&run, &reference, 0.005).unwrap();
        assert!((d.lag_s - 0.003).abs() < 1e-12, "{d:?}");
        assert!(d.max_deviation < 1e-12, "{d:?}");
        // Without the allowed lag the deviation is the slope times the shift: 2π·2·0.003.
        let strict = compare(&run, &reference, 0.0).unwrap();
        assert!((strict.max_deviation - 4.0 * std::f64::consts::PI * 0.003).abs() < 1e-3);
    }

    #[test]
    fn an_offset_is_reported_with_where_it_is_largest() {
        let reference = sine(0.0, 0.0);
        let mut run = sine(0.0, 0.0);
        run[700].1 += 0.5;
        let d = compare(&run, &reference, 0.0).unwrap();
        assert!((d.max_deviation - 0.5).abs() < 1e-12);
        assert!((d.at_t_s - 0.7).abs() < 1e-12);
    }

    #[test]
    fn csv_round_trips_and_bad_lines_are_named() {
        let series = sine(0.0, 0.25);
        let dir = std::env::temp_dir().join(format!("trace-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("z.csv");
        std::fs::write(&path, csv_text("pose.z", &series)).unwrap();
        assert_eq!(read_csv(&path).unwrap(), series);
        std::fs::write(&path, "t_s,pose.z\n0,1\n0.1,x\n").unwrap();
        let err = read_csv(&path).unwrap_err().to_string();
        assert!(err.contains("z.csv:3:"), "{err}");
    }
}
