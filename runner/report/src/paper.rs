//! The paper section's plots: per claim its overlay (and difference) of the claimed signal and,
//! for a replay check, the closed-loop run against the open-loop replay of its voltages. The
//! claims are decided in stewart-exec (`paper_claims`); this module only draws.

use super::figures::NamedPlot;
use super::svg_plot::{decimate_min_max, LinePlot, LineStyle, Series};
use stewart_exec::paper_claims::{difference, target_kind, Claim, ClaimData, ClaimsFile};
use stewart_scenario::signals::SignalId;

/// The plots of every claim of `claims`, aligned with its claims (and so with
/// `paper_claims::evaluate`'s outcomes).
pub fn plots(claims: &ClaimsFile, data: &ClaimData) -> Vec<Vec<NamedPlot>> {
    claims
        .claims
        .iter()
        .map(|claim| claim_plots(claim, data))
        .collect()
}

fn claim_plots(claim: &Claim, data: &ClaimData) -> Vec<NamedPlot> {
    let mut plots = Vec::new();
    if let Some(plot) = &claim.plot {
        let id = SignalId::parse(&plot.signal).expect("checked when loading");
        let y_label = format!("{} [{}]", plot.signal, id.unit());
        let present: Vec<(&String, &Vec<(f64, f64)>)> = plot
            .scenarios
            .iter()
            .filter_map(|s| {
                data.series
                    .get(&(s.clone(), plot.signal.clone()))
                    .map(|v| (s, v))
            })
            .collect();
        if !present.is_empty() {
            plots.push(NamedPlot {
                file_stem: format!("paper_{}", claim.id),
                plot: LinePlot {
                    title: claim.title.clone(),
                    x_label: "t [s]".into(),
                    y_label: y_label.clone(),
                    series: present
                        .iter()
                        .enumerate()
                        .map(|(i, (s, v))| Series {
                            label: s.to_string(),
                            points: decimate_min_max(v),
                            style: if i == 0 {
                                LineStyle::Solid
                            } else {
                                LineStyle::Dashed
                            },
                            colour: i,
                        })
                        .collect(),
                },
            });
        }
        if plot.difference && present.len() >= 2 {
            let delta = difference(present[0].1, present[1].1);
            plots.push(NamedPlot {
                file_stem: format!("paper_{}_difference", claim.id),
                plot: LinePlot {
                    title: format!("{} − {}", present[0].0, present[1].0),
                    x_label: "t [s]".into(),
                    y_label: format!("Δ{} [{}]", plot.signal, id.unit()),
                    series: vec![Series {
                        label: format!("Δ{}", plot.signal),
                        points: decimate_min_max(&delta),
                        style: LineStyle::Solid,
                        colour: 2,
                    }],
                },
            });
        }
    }
    for check in claim.checks.iter().filter_map(|c| c.replay.as_ref()) {
        let (Some(Ok(replay)), Some(run)) = (
            data.replays.get(&check.scenario),
            data.series
                .get(&(check.scenario.clone(), "pose.z".to_string())),
        ) else {
            continue;
        };
        let target = data
            .targets
            .get(&check.scenario)
            .map_or("?", String::as_str);
        let replay_z: Vec<(f64, f64)> =
            replay.replay_pose.iter().map(|(t, p)| (*t, p[2])).collect();
        plots.push(NamedPlot {
            // `serial:/dev/ttyACM0` names a port: only the target kind goes into a file name.
            file_stem: format!("paper_{}_{}", claim.id, target_kind(target)),
            plot: LinePlot {
                title: format!(
                    "{}: closed loop on {target} vs open-loop replay of its voltages",
                    check.scenario
                ),
                x_label: "t [s]".into(),
                y_label: "pose.z [m]".into(),
                series: vec![
                    Series {
                        label: format!("closed loop ({target})"),
                        points: decimate_min_max(run),
                        style: LineStyle::Solid,
                        colour: 0,
                    },
                    Series {
                        label: "open-loop replay".into(),
                        points: decimate_min_max(&replay_z),
                        style: LineStyle::Dashed,
                        colour: 1,
                    },
                ],
            },
        });
    }
    plots
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An overlay of two scenarios with their difference is two plots; a scenario with no
    /// data is left out of the overlay, and none at all is no plot.
    #[test]
    fn an_overlay_with_its_difference_is_two_plots() {
        let claims: ClaimsFile = serde_saphyr::from_str(concat!(
            "claims:\n  - id: all\n    title: t\n    paper: p\n",
            "    plot: {signal: pose.z, scenarios: [a, b], difference: true}\n    checks:\n",
            "      - {criterion: c, change: {scenario: a, signal: pose.z}}\n",
        ))
        .unwrap();
        let mut data = ClaimData::default();
        assert!(plots(&claims, &data)[0].is_empty());
        for (s, z) in [("a", 0.25), ("b", 0.26)] {
            data.series
                .insert((s.into(), "pose.z".into()), vec![(0.0, z), (1.0, z)]);
        }
        let drawn = &plots(&claims, &data)[0];
        let stems: Vec<&str> = drawn.iter().map(|p| p.file_stem.as_str()).collect();
        assert_eq!(stems, ["paper_all", "paper_all_difference"]);
        assert_eq!(drawn[0].plot.series.len(), 2);
    }
}
