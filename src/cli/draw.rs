//! `wingbeat draw`: both wings drawn through the beat from the model's own geometry, for given
//! kinematics, a stored solution, or a condition's global solution.

use crate::cli::args::{AsymmetryArgs, UsageError, flag_error};
use crate::cli::runtime;
use crate::cli::sweep::DbArgs;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;
use wingbeat::commands;
use wingbeat::physics::{FlightCondition, Model, VARIABLE_COUNT};
use wingbeat::store::Store;

/// Draw both wings through the beat (SVG): for given kinematics (as `eval`), for a stored
/// solution (`--solution ID`), or for a condition's global solution (`--sweep NAME --speed V`).
#[derive(Debug, Args)]
pub struct DrawArgs {
    /// Flight speed, m/s (with the kinematics, or with --sweep).
    #[arg(long, value_name = "M/S", allow_negative_numbers = true)]
    speed: Option<f64>,
    /// Climb angle, degrees.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    climb: f64,
    /// Wingbeat frequency, Hz.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    frequency: Option<f64>,
    /// Elevation amplitude, degrees.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    elevation_amplitude: Option<f64>,
    /// Pronation amplitude, degrees.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pronation_amplitude: Option<f64>,
    /// Stroke-plane angle, degrees.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    stroke_plane: Option<f64>,
    /// Upstroke extension amplitude, 0 to 1.
    #[arg(long, value_name = "E", allow_negative_numbers = true)]
    extension_amplitude: Option<f64>,
    #[command(flatten)]
    asymmetry: AsymmetryArgs,
    #[command(flatten)]
    model: wingbeat::options::ModelOptions,
    /// Draw this stored solution (its `solution_id` in solutions_view), with its sweep's model.
    #[arg(long, value_name = "ID", conflicts_with_all = ["sweep", "frequency", "elevation_amplitude", "pronation_amplitude", "stroke_plane", "extension_amplitude", "elevation_offset", "pronation_offset", "downstroke_share"])]
    solution: Option<i64>,
    /// Draw this sweep's global solution at --speed (and --climb), with its model.
    #[arg(long, value_name = "NAME", conflicts_with_all = ["frequency", "elevation_amplitude", "pronation_amplitude", "stroke_plane", "extension_amplitude", "elevation_offset", "pronation_offset", "downstroke_share"])]
    sweep: Option<String>,
    #[command(flatten)]
    db: DbArgs,
    /// The SVG file to write.
    #[arg(long, default_value = "wingbeat.svg", value_name = "FILE.svg")]
    out: PathBuf,
    /// Moments of the beat to draw.
    #[arg(long, default_value_t = 8)]
    phases: usize,
    /// Views, comma-separated: front, side, top (default all three; with --animate front,side).
    #[arg(long, value_delimiter = ',', value_name = "VIEWS")]
    views: Option<Vec<String>>,
    /// One looping animation of the whole beat (SMIL: it plays in a browser, no script).
    #[arg(long)]
    animate: bool,
    /// With --animate: how many times slower than the real beat.
    #[arg(long, default_value_t = 10.0, value_name = "K")]
    slow: f64,
}

/// `wingbeat draw`.
pub fn run(args: DrawArgs) -> anyhow::Result<()> {
    let (model, condition, variables, origin) = subject_of(&args)?;
    let request = commands::DrawRequest {
        phases: args.phases,
        views: args.views.clone(),
        animate: args.animate,
        slow: args.slow,
    };
    let wingbeat = commands::StoredWingbeat {
        model,
        condition,
        variables,
        origin,
    };
    let svg = commands::draw(&wingbeat, &request)?;
    std::fs::write(&args.out, svg).with_context(|| format!("--out {}", args.out.display()))?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// The model, condition and kinematics (user units) to draw, and where they come from.
fn subject_of(
    args: &DrawArgs,
) -> anyhow::Result<(Model, FlightCondition, [f64; VARIABLE_COUNT], String)> {
    let found = |w: commands::StoredWingbeat| (w.model, w.condition, w.variables, w.origin);
    if let Some(id) = args.solution {
        return Ok(found(runtime()?.block_on(Store::reading(
            &args.db.db,
            async |store: &Store| commands::stored_solution(store, id).await,
        ))?));
    }
    let speed = args
        .speed
        .ok_or_else(|| UsageError("--speed is required (or --solution ID)".to_string()))?;
    let condition = FlightCondition::new(speed, args.climb);
    condition.validate().map_err(flag_error)?;
    if let Some(name) = &args.sweep {
        return Ok(found(runtime()?.block_on(Store::reading(
            &args.db.db,
            async |store: &Store| commands::global_solution(store, name, speed, args.climb).await,
        ))?));
    }
    let flags = [
        ("--frequency", args.frequency),
        ("--elevation-amplitude", args.elevation_amplitude),
        ("--pronation-amplitude", args.pronation_amplitude),
        ("--stroke-plane", args.stroke_plane),
        ("--extension-amplitude", args.extension_amplitude),
    ];
    let mut variables = [0.0; 5];
    for (slot, (flag, value)) in variables.iter_mut().zip(flags) {
        *slot = value.ok_or_else(|| {
            UsageError(format!(
                "{flag} is required: give the five variables, --solution ID, or --sweep NAME"
            ))
        })?;
    }
    Ok((
        commands::model(&args.model)?,
        condition,
        args.asymmetry.variables(variables),
        String::new(),
    ))
}
