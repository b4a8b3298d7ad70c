//! `stewart-run inspect --workspace`: the reachable region of a parameter set. On a grid of
//! roll × pitch (or x × y), the heave interval `[z_min, z_max]` that the stroke, the joint
//! angles and the leg clearance allow (`stewart_model::heave_interval`), printed as a table,
//! as JSON, and plotted as an SVG heat map of `z_max − z_min`.

use serde::Serialize;
use std::fmt::Write as _;
use stewart_model::{
    heave_interval, Geometry, HeaveInterval, HeaveSearch, MechanismLimits, Params,
};

/// Which two pose coordinates the grid spans (the others stay at the home pose).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WorkspacePlane {
    /// Rows roll, columns pitch, degrees.
    RollPitch,
    /// Rows y, columns x, millimetres.
    #[value(name = "x-y")]
    #[serde(rename = "x-y")]
    Xy,
}

impl WorkspacePlane {
    /// Pose indices of the (row, column) axes.
    fn axes(self) -> (usize, usize) {
        match self {
            WorkspacePlane::RollPitch => (3, 4),
            WorkspacePlane::Xy => (1, 0),
        }
    }

    /// Names with units of the (row, column) axes.
    fn labels(self) -> (&'static str, &'static str) {
        match self {
            WorkspacePlane::RollPitch => ("roll [°]", "pitch [°]"),
            WorkspacePlane::Xy => ("y [mm]", "x [mm]"),
        }
    }

    /// Grid value (degrees or millimetres) to pose units (rad or m).
    fn to_pose_units(self, value: f64) -> f64 {
        match self {
            WorkspacePlane::RollPitch => value.to_radians(),
            WorkspacePlane::Xy => value * 1e-3,
        }
    }

    /// Default half-width of the grid, in grid units.
    pub fn default_extent(self) -> f64 {
        match self {
            WorkspacePlane::RollPitch => 20.0,
            WorkspacePlane::Xy => 80.0,
        }
    }
}

/// The heave intervals on a grid.
#[derive(Debug, Serialize)]
pub struct WorkspaceMap {
    pub plane: WorkspacePlane,
    pub row_axis: &'static str,
    pub column_axis: &'static str,
    /// Grid values in degrees (roll-pitch) or millimetres (x-y).
    pub row_values: Vec<f64>,
    pub column_values: Vec<f64>,
    /// `cells[row][column]`: the widest reachable heave interval, m, or null.
    pub cells: Vec<Vec<Option<HeaveInterval>>>,
    /// The pose the grid is centred on (the parameter set's home).
    pub home_pose: [f64; 6],
    pub min_leg_axis_distance_m: f64,
    pub max_base_joint_angle_deg: f64,
    pub max_platform_joint_angle_deg: f64,
}

/// `cells` values from `−extent` to `+extent` (an odd count includes 0).
fn grid_values(extent: f64, cells: usize) -> Vec<f64> {
    if cells == 1 {
        return vec![0.0];
    }
    (0..cells)
        .map(|k| -extent + 2.0 * extent * k as f64 / (cells - 1) as f64)
        .collect()
}

/// Computes the map around the home pose.
pub fn workspace_map(
    params: &Params,
    limits: &MechanismLimits,
    plane: WorkspacePlane,
    extent: f64,
    cells: usize,
) -> WorkspaceMap {
    let geometry = Geometry::from_params(params);
    let home = params.home.as_pose();
    let values = grid_values(extent, cells);
    let (row_axis, column_axis) = plane.axes();
    let search = HeaveSearch::default();
    let grid = values
        .iter()
        .map(|&row| {
            values
                .iter()
                .map(|&column| {
                    let mut pose = home;
                    pose[row_axis] += plane.to_pose_units(row);
                    pose[column_axis] += plane.to_pose_units(column);
                    heave_interval(params, &geometry, limits, &pose, &search)
                })
                .collect()
        })
        .collect();
    let (row_label, column_label) = plane.labels();
    WorkspaceMap {
        plane,
        row_axis: row_label,
        column_axis: column_label,
        row_values: values.clone(),
        column_values: values,
        cells: grid,
        home_pose: home,
        min_leg_axis_distance_m: limits.min_leg_axis_distance_m,
        max_base_joint_angle_deg: limits.max_base_joint_angle_rad.to_degrees(),
        max_platform_joint_angle_deg: limits.max_platform_joint_angle_rad.to_degrees(),
    }
}

/// The table: one row per row value, each cell `z_min–z_max` in mm, `·` where unreachable.
pub fn render_table(map: &WorkspaceMap) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "reachable heave z_min-z_max [mm] (stroke, joints ≤ {:.0}°/{:.0}°, leg axes ≥ {:.0} mm apart); rows {}, columns {}; other coordinates at home {:?}",
        map.max_base_joint_angle_deg,
        map.max_platform_joint_angle_deg,
        map.min_leg_axis_distance_m * 1e3,
        map.row_axis,
        map.column_axis,
        map.home_pose
    );
    let _ = write!(out, "{:>9}", "");
    for c in &map.column_values {
        let _ = write!(out, " {c:>9.1}");
    }
    out.push('\n');
    for (r, row) in map.row_values.iter().zip(&map.cells) {
        let _ = write!(out, "{r:>9.1}");
        for cell in row {
            match cell {
                Some(i) => {
                    let _ = write!(out, " {:>4.0}-{:<4.0}", i.min_m * 1e3, i.max_m * 1e3);
                }
                None => {
                    let _ = write!(out, " {:>9}", "·");
                }
            }
        }
        out.push('\n');
    }
    out
}

/// A colour on a perceptually ordered dark-blue → green → yellow ramp, `u ∈ [0, 1]`.
fn ramp_colour(u: f64) -> String {
    const ANCHORS: [(f64, [f64; 3]); 5] = [
        (0.00, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.50, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.00, [253.0, 231.0, 37.0]),
    ];
    let u = u.clamp(0.0, 1.0);
    let k = ANCHORS
        .windows(2)
        .position(|w| u <= w[1].0)
        .unwrap_or(ANCHORS.len() - 2);
    let ((u0, c0), (u1, c1)) = (ANCHORS[k], ANCHORS[k + 1]);
    let s = (u - u0) / (u1 - u0);
    let c: Vec<u8> = (0..3)
        .map(|i| (c0[i] + s * (c1[i] - c0[i])).round() as u8)
        .collect();
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// Escapes text for SVG content.
fn xml_text(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The heat map: cells coloured by `z_max − z_min` (mm), grey where unreachable, a colour bar,
/// labelled axes and the home pose marked.
pub fn render_svg(map: &WorkspaceMap) -> String {
    const LEFT: f64 = 90.0;
    const TOP: f64 = 60.0;
    const PLOT: f64 = 420.0;
    const BAR_X: f64 = LEFT + PLOT + 40.0;
    const BAR_W: f64 = 22.0;
    const WIDTH: f64 = BAR_X + BAR_W + 120.0;
    const HEIGHT: f64 = TOP + PLOT + 80.0;
    let rows = map.row_values.len();
    let columns = map.column_values.len();
    let (cell_w, cell_h) = (PLOT / columns as f64, PLOT / rows as f64);
    let spans: Vec<f64> = map
        .cells
        .iter()
        .flatten()
        .flatten()
        .map(|i| i.span_m() * 1e3)
        .collect();
    let span_max = spans.iter().cloned().fold(0.0, f64::max).max(1e-9);
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        svg,
        r#"<rect x="0" y="0" width="{WIDTH}" height="{HEIGHT}" fill="white"/>"#
    );
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="24" text-anchor="middle" font-size="15">{}</text>"#,
        LEFT + PLOT / 2.0,
        xml_text(&format!(
            "Reachable heave range z_max − z_min over {} × {}",
            map.row_axis, map.column_axis
        ))
    );
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="42" text-anchor="middle" font-size="11" fill="dimgray">{}</text>"#,
        LEFT + PLOT / 2.0,
        xml_text(&format!(
            "stroke, joint angles ≤ {:.0}°, leg axes ≥ {:.0} mm apart; grey: unreachable at any z",
            map.max_base_joint_angle_deg
                .max(map.max_platform_joint_angle_deg),
            map.min_leg_axis_distance_m * 1e3
        ))
    );
    // Cells: row 0 (most negative) at the bottom.
    for (r, row) in map.cells.iter().enumerate() {
        let y = TOP + PLOT - (r as f64 + 1.0) * cell_h;
        for (c, cell) in row.iter().enumerate() {
            let x = LEFT + c as f64 * cell_w;
            let (fill, title) = match cell {
                Some(i) => (
                    ramp_colour(i.span_m() * 1e3 / span_max),
                    format!(
                        "{} {:.1}, {} {:.1}: z {:.1}–{:.1} mm",
                        map.row_axis,
                        map.row_values[r],
                        map.column_axis,
                        map.column_values[c],
                        i.min_m * 1e3,
                        i.max_m * 1e3
                    ),
                ),
                None => (
                    "#d9d9d9".to_string(),
                    format!(
                        "{} {:.1}, {} {:.1}: unreachable",
                        map.row_axis, map.row_values[r], map.column_axis, map.column_values[c]
                    ),
                ),
            };
            let _ = writeln!(
                svg,
                r#"<rect x="{x:.2}" y="{y:.2}" width="{cell_w:.2}" height="{cell_h:.2}" fill="{fill}" stroke="white" stroke-width="0.5"><title>{}</title></rect>"#,
                xml_text(&title)
            );
        }
    }
    let _ = writeln!(
        svg,
        r#"<rect x="{LEFT}" y="{TOP}" width="{PLOT}" height="{PLOT}" fill="none" stroke="black"/>"#
    );
    // Ticks and labels: at most about nine per axis.
    let tick_every = |n: usize| n.div_ceil(9).max(1);
    for (c, value) in map.column_values.iter().enumerate() {
        if c % tick_every(columns) != 0 && c + 1 != columns {
            continue;
        }
        let x = LEFT + (c as f64 + 0.5) * cell_w;
        let _ = writeln!(
            svg,
            r#"<line x1="{x:.2}" y1="{}" x2="{x:.2}" y2="{}" stroke="black"/><text x="{x:.2}" y="{}" text-anchor="middle">{value:.0}</text>"#,
            TOP + PLOT,
            TOP + PLOT + 5.0,
            TOP + PLOT + 19.0
        );
    }
    for (r, value) in map.row_values.iter().enumerate() {
        if r % tick_every(rows) != 0 && r + 1 != rows {
            continue;
        }
        let y = TOP + PLOT - (r as f64 + 0.5) * cell_h;
        let _ = writeln!(
            svg,
            r#"<line x1="{}" y1="{y:.2}" x2="{LEFT}" y2="{y:.2}" stroke="black"/><text x="{}" y="{:.2}" text-anchor="end">{value:.0}</text>"#,
            LEFT - 5.0,
            LEFT - 8.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="{}" text-anchor="middle" font-size="13">{}</text>"#,
        LEFT + PLOT / 2.0,
        TOP + PLOT + 42.0,
        xml_text(map.column_axis)
    );
    let _ = writeln!(
        svg,
        r#"<text x="30" y="{}" text-anchor="middle" font-size="13" transform="rotate(-90 30 {})">{}</text>"#,
        TOP + PLOT / 2.0,
        TOP + PLOT / 2.0,
        xml_text(map.row_axis)
    );
    // The home pose: the grid's zero, marked where it falls.
    let zero_x = position_of_zero(&map.column_values).map(|c| LEFT + (c + 0.5) * cell_w);
    let zero_y = position_of_zero(&map.row_values).map(|r| TOP + PLOT - (r + 0.5) * cell_h);
    if let (Some(x), Some(y)) = (zero_x, zero_y) {
        let _ = writeln!(
            svg,
            r#"<circle cx="{x:.2}" cy="{y:.2}" r="5" fill="none" stroke="white" stroke-width="2"/><circle cx="{x:.2}" cy="{y:.2}" r="5" fill="none" stroke="black" stroke-width="1"/><text x="{:.2}" y="{:.2}" font-size="12" fill="black" stroke="white" stroke-width="3" paint-order="stroke">home</text>"#,
            x + 8.0,
            y - 6.0
        );
    }
    // Colour bar, 0 mm at the bottom.
    const STEPS: usize = 64;
    for k in 0..STEPS {
        let u = (k as f64 + 0.5) / STEPS as f64;
        let h = PLOT / STEPS as f64;
        let y = TOP + PLOT - (k as f64 + 1.0) * h;
        let _ = writeln!(
            svg,
            r#"<rect x="{BAR_X}" y="{y:.2}" width="{BAR_W}" height="{:.2}" fill="{}"/>"#,
            h + 0.3,
            ramp_colour(u)
        );
    }
    let _ = writeln!(
        svg,
        r#"<rect x="{BAR_X}" y="{TOP}" width="{BAR_W}" height="{PLOT}" fill="none" stroke="black"/>"#
    );
    for k in 0..=4 {
        let value = span_max * k as f64 / 4.0;
        let y = TOP + PLOT - PLOT * k as f64 / 4.0;
        let _ = writeln!(
            svg,
            r#"<line x1="{}" y1="{y:.2}" x2="{}" y2="{y:.2}" stroke="black"/><text x="{}" y="{:.2}">{value:.0}</text>"#,
            BAR_X + BAR_W,
            BAR_X + BAR_W + 5.0,
            BAR_X + BAR_W + 8.0,
            y + 4.0
        );
    }
    let bar_label_x = BAR_X + BAR_W + 52.0;
    let _ = writeln!(
        svg,
        r#"<text x="{bar_label_x}" y="{}" text-anchor="middle" font-size="13" transform="rotate(-90 {bar_label_x} {})">heave range z_max − z_min [mm]</text>"#,
        TOP + PLOT / 2.0,
        TOP + PLOT / 2.0
    );
    svg.push_str("</svg>\n");
    svg
}

/// The fractional grid index of the value 0 (linear between grid values), if inside the grid.
fn position_of_zero(values: &[f64]) -> Option<f64> {
    let (first, last) = (*values.first()?, *values.last()?);
    if values.len() == 1 {
        return (first == 0.0).then_some(0.0);
    }
    if !(first <= 0.0 && last >= 0.0) {
        return None;
    }
    Some(-first / (last - first) * (values.len() - 1) as f64)
}
