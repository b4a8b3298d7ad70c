//! The `sweep:` section as written in YAML (documented in scenarios/README.md, "Sweeps").

use serde::Deserialize;
use serde_saphyr::Spanned;
use std::collections::BTreeMap;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Every combination of these values (dotted path → list), paths in sorted order.
    #[serde(default)]
    pub grid: BTreeMap<String, Spanned<Vec<serde_json::Value>>>,
    /// `count` random draws (combined with every grid point when both are given).
    pub random: Option<Spanned<RandomSpec>>,
    /// The metric aggregated over the variants (worst = largest), e.g. `max_error_pose.z`.
    pub metric: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSpec {
    pub count: u32,
    #[serde(default)]
    pub seed: u64,
    pub params: BTreeMap<String, Spanned<Distribution>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum Distribution {
    /// `[lo, hi]`.
    Uniform([f64; 2]),
    /// `[mu, sigma]`.
    Normal([f64; 2]),
}
