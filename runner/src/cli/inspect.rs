//! `stewart-run inspect --pose ...`: the model at one pose, for students and for debugging:
//! leg lengths (eq. 7), Jacobian J (eq. 5), mass matrix M, Coriolis/centrifugal term V·Ẋ and
//! gravity G (eq. 1), and the voltages that hold the platform still.

use crate::cli::exit::{CliError, Outcome};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use stewart_model::{
    hold_voltages, inverse_kinematics, jacobian, Geometry, Model, ParamError, Params,
};

#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Pose `x,y,z,roll,pitch,yaw` in metres and radians, e.g. 0,0,0.25,0,0,0.
    #[arg(long, value_name = "X,Y,Z,ROLL,PITCH,YAW", value_parser = parse_six, allow_hyphen_values = true, required_unless_present = "workspace")]
    pub pose: Option<[f64; 6]>,
    /// Instead of one pose: the reachable region, the heave interval [z_min, z_max] allowed by
    /// the stroke, the joint angles and the leg clearance on a grid around home.
    #[arg(long, conflicts_with_all = ["pose", "rate"])]
    pub workspace: bool,
    /// With --workspace: the grid's plane (the other coordinates stay at home).
    #[arg(long, value_enum, default_value = "roll-pitch", requires = "workspace")]
    pub plane: super::workspace::WorkspacePlane,
    /// With --workspace: half-width of the grid, degrees (roll-pitch) or mm (x-y); default
    /// 20° or 80 mm.
    #[arg(long, value_name = "EXTENT", requires = "workspace", value_parser = parse_positive)]
    pub extent: Option<f64>,
    /// With --workspace: grid points per axis (odd counts include the home pose).
    #[arg(long, value_name = "N", default_value_t = 17, requires = "workspace", value_parser = clap::value_parser!(u16).range(1..=201))]
    pub cells: u16,
    /// With --workspace: also plot the map as an SVG heat map to this file.
    #[arg(long, value_name = "FILE", requires = "workspace")]
    pub svg: Option<PathBuf>,
    /// Pose rate (Euler-angle rates) `ẋ,ẏ,ż,roll̇,pitcḣ,yaẇ` in m/s and rad/s, for V·Ẋ.
    #[arg(long, value_name = "RATES", value_parser = parse_six, allow_hyphen_values = true)]
    pub rate: Option<[f64; 6]>,
    /// Parameter-set YAML file (default: the built-in set).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

fn parse_positive(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{text}` is not a positive number")),
    }
}

fn parse_six(text: &str) -> Result<[f64; 6], String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{}` is not a finite number", v.trim()))
        })
        .collect::<Result<_, _>>()?;
    <[f64; 6]>::try_from(values.as_slice())
        .map_err(|_| format!("expected 6 comma-separated numbers, got {}", values.len()))
}

/// Why `inspect` printed nothing: a missing or misplaced option, a bad parameter file, or an SVG
/// that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum InspectError {
    /// `--svg` or `--extent` without `--workspace`.
    #[error("error: --svg and --extent belong to --workspace\n  help: add --workspace, or drop them to inspect one pose")]
    WorkspaceOptionsAlone,
    /// Neither `--pose` nor `--workspace`.
    #[error("error: give --pose x,y,z,roll,pitch,yaw or --workspace")]
    NoPose,
    /// The `--params` file cannot be read.
    #[error("{}: error: cannot read: {source}", path.display())]
    ReadParams {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The `--params` file is not a parameter set.
    #[error("{}: error: {source}", path.display())]
    ParamsFile { path: PathBuf, source: ParamError },
    /// The parameter set does not make a model.
    #[error("error: invalid parameter set: {0}")]
    InvalidParams(#[source] ParamError),
    /// The `--svg` file cannot be written.
    #[error("{}: error: cannot write the SVG: {source}\n  help: check that the directory exists", path.display())]
    WriteSvg {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The JSON output could not be made.
    #[error("{0}")]
    Json(#[source] serde_json::Error),
}

/// Everything `inspect` prints.
#[derive(Debug, Serialize)]
struct Inspection {
    pose: [f64; 6],
    pose_rate: [f64; 6],
    leg_length_m: [f64; 6],
    /// Leg rates `L̇ = J·Ẋ` (eq. 5), m/s.
    leg_rate_m_s: [f64; 6],
    within_stroke: bool,
    jacobian: [[f64; 6]; 6],
    mass_matrix: [[f64; 6]; 6],
    coriolis_v_xdot: [f64; 6],
    gravity: [f64; 6],
    /// Voltages that hold the platform at rest at this pose, V (null if not possible).
    hold_voltage_v: Option<[f64; 6]>,
    hold_voltage_error: Option<String>,
    params: Params,
}

/// Exit code 0, or 1 when the pose puts a leg outside its stroke (the numbers are printed
/// either way), 2 on bad input.
pub fn execute(args: &InspectArgs) -> Result<Outcome, CliError> {
    let (text, within_stroke) = inspect(args)?;
    out!("{text}");
    Ok(if within_stroke {
        Outcome::Passed
    } else {
        Outcome::Failed
    })
}

/// The text (or JSON) to print, and whether the pose is within the stroke (`--workspace`:
/// always true, the map reports each cell).
fn inspect(args: &InspectArgs) -> Result<(String, bool), InspectError> {
    let params = load_params(args)?;
    if args.workspace {
        return workspace(args, &params).map(|text| (text, true));
    }
    if args.svg.is_some() || args.extent.is_some() {
        return Err(InspectError::WorkspaceOptionsAlone);
    }
    let Some(pose) = args.pose else {
        return Err(InspectError::NoPose);
    };
    let model = Model::new(&params).map_err(InspectError::InvalidParams)?;
    let geometry = Geometry::from_params(&params);
    let pose_rate = args.rate.unwrap_or([0.0; 6]);
    let legs = inverse_kinematics(&geometry, &pose);
    let j = jacobian(&geometry, &pose);
    let leg_rate_m_s = std::array::from_fn(|i| (0..6).map(|c| j[i][c] * pose_rate[c]).sum());
    let (hold_voltage_v, hold_voltage_error) = match hold_voltages(&params, &pose) {
        Ok(v) => (Some(v), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let inspection = Inspection {
        pose,
        pose_rate,
        leg_length_m: legs.length_m,
        leg_rate_m_s,
        within_stroke: stewart_model::check_stroke(&params, &legs.length_m).is_ok(),
        jacobian: j,
        mass_matrix: model.mass_matrix(&pose),
        coriolis_v_xdot: model.bias_vector(&pose, &pose_rate),
        gravity: model.gravity_vector(&pose),
        hold_voltage_v,
        hold_voltage_error,
        params,
    };
    let within_stroke = inspection.within_stroke;
    if args.json {
        let mut text = serde_json::to_string_pretty(&inspection).map_err(InspectError::Json)?;
        text.push('\n');
        return Ok((text, within_stroke));
    }
    Ok((render_text(&inspection), within_stroke))
}

/// The parameter set from `--params`, or the built-in one.
fn load_params(args: &InspectArgs) -> Result<Params, InspectError> {
    let params = match &args.params {
        None => Params::default(),
        Some(path) => {
            let text = stewart_scenario::input_file::read_text(
                path,
                stewart_scenario::input_file::MAX_PARAMS_BYTES,
                "a parameter file",
            )
            .map_err(|source| InspectError::ReadParams {
                path: path.clone(),
                source,
            })?;
            Params::from_yaml_str(&text).map_err(|source| InspectError::ParamsFile {
                path: path.clone(),
                source,
            })?
        }
    };
    params.validate().map_err(InspectError::InvalidParams)?;
    Ok(params)
}

/// `--workspace`: the map as a table or JSON, and the SVG if asked.
fn workspace(args: &InspectArgs, params: &Params) -> Result<String, InspectError> {
    use super::workspace::{render_svg, render_table, workspace_map};
    let extent = args.extent.unwrap_or_else(|| args.plane.default_extent());
    let map = workspace_map(
        params,
        &stewart_model::MechanismLimits::default(),
        args.plane,
        extent,
        usize::from(args.cells),
    );
    if let Some(path) = &args.svg {
        stewart_scenario::atomic_file::write(path, render_svg(&map)).map_err(|source| {
            InspectError::WriteSvg {
                path: path.clone(),
                source,
            }
        })?;
    }
    if args.json {
        let mut text = serde_json::to_string_pretty(&map).map_err(InspectError::Json)?;
        text.push('\n');
        return Ok(text);
    }
    Ok(render_table(&map))
}

/// Columns a title takes on a terminal: combining marks (the dot of L̇) take none.
fn display_width(text: &str) -> usize {
    text.chars()
        .filter(|c| !('\u{0300}'..='\u{036F}').contains(c))
        .count()
}

fn vector(out: &mut String, title: &str, v: &[f64; 6]) {
    let _ = write!(
        out,
        "{title}{:pad$}",
        "",
        pad = 34usize.saturating_sub(display_width(title))
    );
    for x in v {
        let _ = write!(out, " {x:>12.6}");
    }
    out.push('\n');
}

fn matrix(out: &mut String, title: &str, m: &[[f64; 6]; 6]) {
    let _ = writeln!(out, "{title}");
    for row in m {
        let _ = write!(out, "  ");
        for x in row {
            let _ = write!(out, " {x:>12.6}");
        }
        out.push('\n');
    }
}

fn render_text(i: &Inspection) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "pose [x y z m, roll pitch yaw rad] and rates; R = Rz(yaw)·Ry(pitch)·Rx(roll)"
    );
    vector(&mut out, "pose X", &i.pose);
    vector(&mut out, "pose rate Ẋ", &i.pose_rate);
    vector(&mut out, "leg lengths L (eq. 7) [m]", &i.leg_length_m);
    vector(&mut out, "leg rates L̇ = J·Ẋ (eq. 5) [m/s]", &i.leg_rate_m_s);
    let _ = writeln!(
        out,
        "within stroke [{}, {}] m: {}",
        i.params.leg.stroke_min_m,
        i.params.leg.stroke_max_m,
        if i.within_stroke {
            "yes"
        } else {
            "NO (exit code 1)"
        }
    );
    matrix(
        &mut out,
        "Jacobian J (eq. 5), rows = legs 1..6",
        &i.jacobian,
    );
    matrix(&mut out, "mass matrix M (eq. 1)", &i.mass_matrix);
    vector(
        &mut out,
        "Coriolis/centrifugal V·Ẋ (eq. 1)",
        &i.coriolis_v_xdot,
    );
    vector(&mut out, "gravity G (eq. 1)", &i.gravity);
    match (&i.hold_voltage_v, &i.hold_voltage_error) {
        (Some(v), _) => vector(&mut out, "hold voltages [V]", v),
        (None, Some(e)) => {
            let _ = writeln!(out, "hold voltages: not available: {e}");
        }
        (None, None) => {}
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inspect_errors_name_the_file_or_option_and_what_to_do() {
        assert_eq!(
            InspectError::WorkspaceOptionsAlone.to_string(),
            "error: --svg and --extent belong to --workspace\n  help: add --workspace, or drop them to inspect one pose"
        );
        assert_eq!(
            InspectError::NoPose.to_string(),
            "error: give --pose x,y,z,roll,pitch,yaw or --workspace"
        );
        let path = PathBuf::from("p.yaml");
        assert_eq!(
            InspectError::ReadParams {
                path: path.clone(),
                source: std::io::Error::other("gone"),
            }
            .to_string(),
            "p.yaml: error: cannot read: gone"
        );
        let not_params = Params::from_yaml_str("leg: [").unwrap_err();
        let said = format!("p.yaml: error: {not_params}");
        assert_eq!(
            InspectError::ParamsFile {
                path: path.clone(),
                source: not_params,
            }
            .to_string(),
            said
        );
        let mut params = Params::default();
        params.leg.stroke_max_m = params.leg.stroke_min_m;
        let invalid = params.validate().unwrap_err();
        let said = format!("error: invalid parameter set: {invalid}");
        assert_eq!(InspectError::InvalidParams(invalid).to_string(), said);
        assert_eq!(
            InspectError::WriteSvg {
                path: PathBuf::from("no/map.svg"),
                source: std::io::Error::other("no directory"),
            }
            .to_string(),
            "no/map.svg: error: cannot write the SVG: no directory\n  help: check that the directory exists"
        );
    }
}
