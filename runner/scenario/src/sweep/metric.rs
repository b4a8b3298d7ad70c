//! The metric a sweep aggregates (`sweep.metric`): its names, checked when the sweep is
//! resolved, and its value in a run's summary.json `metrics` object.

use serde_json::Value;

/// Metric names: a `Metrics` field, with `.<axis>` (x, y, z, roll, pitch, yaw) for pose
/// arrays and maps, `.<leg>` (1..6) for leg arrays.
pub const METRIC_HELP: &str = "max_error_pose.<axis>, rms_error_pose.<axis>, final_pose.<axis>, \
    max_error_leg_m.<leg>, rms_error_leg_m.<leg>, settling_time_s.<axis>, overshoot_percent.<axis>, \
    peak_current_a, energy_in_j (axis: x y z roll pitch yaw; leg: 1..6)";

const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

fn split_metric(metric: &str) -> (&str, Option<&str>) {
    match metric.split_once('.') {
        Some((field, part)) => (field, Some(part)),
        None => (metric, None),
    }
}

/// Whether `metric` names a metric of a run.
pub fn is_known_metric(metric: &str) -> bool {
    let (field, part) = split_metric(metric);
    let axis = |p: Option<&str>| p.is_some_and(|p| AXES.contains(&p));
    let leg = |p: Option<&str>| {
        p.and_then(|p| p.parse::<usize>().ok())
            .is_some_and(|l| (1..=6).contains(&l))
    };
    match field {
        "max_error_pose" | "rms_error_pose" | "final_pose" | "settling_time_s"
        | "overshoot_percent" => axis(part),
        "max_error_leg_m" | "rms_error_leg_m" => leg(part),
        "peak_current_a" | "energy_in_j" => part.is_none(),
        _ => false,
    }
}

/// The value of `metric` in a run's `metrics` object (None when absent or null).
pub fn metric_value(metrics: &Value, metric: &str) -> Option<f64> {
    let (field, part) = split_metric(metric);
    let node = metrics.get(field)?;
    let node = match (node, part) {
        (Value::Array(items), Some(p)) => {
            let index = AXES
                .iter()
                .position(|a| *a == p)
                .or_else(|| p.parse::<usize>().ok().map(|l| l - 1))?;
            items.get(index)?
        }
        (Value::Object(map), Some(p)) => map.get(p)?,
        (other, None) => other,
        _ => return None,
    };
    node.as_f64()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn metric_names_resolve_against_the_metrics_layout() {
        let m = json!({"rms_error_leg_m": [1, 2, 3, 4, 5, 6], "settling_time_s": {"z": 0.5}, "peak_current_a": 2.0});
        assert_eq!(metric_value(&m, "rms_error_leg_m.4"), Some(4.0));
        assert_eq!(metric_value(&m, "settling_time_s.z"), Some(0.5));
        assert_eq!(metric_value(&m, "peak_current_a"), Some(2.0));
        assert!(is_known_metric("overshoot_percent.pitch"));
        assert!(!is_known_metric("max_error_pose.w"));
        assert!(!is_known_metric("rms_error_leg_m.7"));
    }
}
