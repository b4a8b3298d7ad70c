//! The viewer layout, sent with every recording (Rerun's Rust blueprint API, `rerun::blueprint`,
//! available since 0.2x and in 0.36): the 3D platform on the left with the scenario text in a
//! tab, a grid of time-series plots on the right (one per [`super::rerun_log::plots`]), and the
//! time panel on the `sim_time` timeline. Nothing to set up in the viewer.

use super::rerun_log::{plots, SIM_TIME};
use rerun::blueprint::{
    Blueprint, ContainerLike, Grid, Horizontal, Spatial3DView, Tabs, TextDocumentView, TimePanel,
    TimeSeriesView,
};

/// The layout for one run.
pub fn run_blueprint() -> Blueprint {
    let scene: ContainerLike = Tabs::new([
        Spatial3DView::new("platform").with_origin("/world").into(),
        TextDocumentView::new("scenario")
            .with_origin("/run/scenario")
            .into(),
    ])
    .into();
    let charts: Vec<ContainerLike> = plots()
        .iter()
        .map(|plot| {
            TimeSeriesView::new(plot.title)
                .with_origin(format!("/{}", plot.path))
                .into()
        })
        .collect();
    Blueprint::new(
        Horizontal::new([scene, Grid::new(charts).with_grid_columns(3).into()])
            .with_column_shares([2.0_f32, 3.0]),
    )
    .with_auto_views(false)
    .with_time_panel(TimePanel::new().with_timeline(SIM_TIME))
}
