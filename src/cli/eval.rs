//! `wingbeat eval`: one wingbeat at one flight condition.

use crate::cli::args::{AsymmetryArgs, ConditionArgs, UsageError, flag_error};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use wingbeat::commands;
use wingbeat::physics::TraceRow;

/// Evaluate one wingbeat: forces, induced velocity and power.
#[derive(Debug, Args)]
pub struct EvalArgs {
    #[command(flatten)]
    condition: ConditionArgs,
    /// Wingbeat frequency, Hz.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    frequency: f64,
    /// Elevation amplitude, degrees.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    elevation_amplitude: f64,
    /// Pronation amplitude, degrees.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pronation_amplitude: f64,
    /// Stroke-plane angle, degrees (0 vertical, -90 horizontal).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    stroke_plane: f64,
    /// Upstroke extension amplitude, 0 (fully flexed) to 1 (fully extended).
    #[arg(long, value_name = "E", allow_negative_numbers = true)]
    extension_amplitude: f64,
    #[command(flatten)]
    asymmetry: AsymmetryArgs,
    #[command(flatten)]
    model: wingbeat::options::ModelOptions,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Write one CSV row per time step to FILE.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
}

pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let condition = args.condition.condition()?;
    let values = args.asymmetry.variables([
        args.frequency,
        args.elevation_amplitude,
        args.pronation_amplitude,
        args.stroke_plane,
        args.extension_amplitude,
    ]);
    let wingbeat = commands::wingbeat_from_user(values).map_err(flag_error)?;
    let model = commands::model(&args.model)?;
    let (evaluation, budget) = commands::evaluate(&model, &condition, &wingbeat);
    let (ev, budget) = (&evaluation, &budget);
    let mut traced = 0;
    if let Some(path) = &args.trace {
        let rows = model.trace(&condition, &wingbeat).rows;
        traced = rows.len();
        write_trace(path, &rows)
            .map_err(|e| UsageError(format!("--trace {}: cannot write: {e}", path.display())))?;
    }
    let mut stdout = std::io::stdout().lock();
    if args.json {
        let json =
            commands::eval_json(&model, &condition, args.condition.climb, values, ev, budget);
        writeln!(stdout, "{}", serde_json::to_string_pretty(&json)?)?;
    } else {
        print_table(
            &mut stdout,
            &model,
            &condition,
            args.condition.climb,
            ev,
            budget,
        )?;
        if let Some(path) = &args.trace {
            writeln!(stdout, "  trace: {traced} rows in {}", path.display())?;
        }
    }
    Ok(())
}

/// The evaluation as the human-readable table of `eval` without `--json`.
fn print_table(
    out: &mut impl Write,
    model: &wingbeat::physics::Model,
    condition: &wingbeat::physics::FlightCondition,
    climb_deg: f64,
    ev: &wingbeat::physics::Evaluation<f64>,
    budget: &wingbeat::physics::EnergyBudget,
) -> std::io::Result<()> {
    let settings = model.settings();
    let residual = ev.residual_n();
    let w = model.bird().weight_n();
    let (n, j) = settings.discretisation();
    writeln!(
        out,
        "{} at {} m/s, climb {} deg ({} power, {} induced velocity, N={n}, J={j})",
        model.bird().name,
        condition.speed_mps,
        climb_deg,
        settings.power.name(),
        settings.induced.name(),
    )?;
    writeln!(out, "                          x (along path)   z (normal)")?;
    writeln!(
        out,
        "  required force     N  {:>14.6} {:>12.6}",
        ev.required_force_n[0], ev.required_force_n[1]
    )?;
    writeln!(
        out,
        "  mean force         N  {:>14.6} {:>12.6}",
        ev.mean_force_n[0], ev.mean_force_n[1]
    )?;
    writeln!(
        out,
        "  residual           N  {:>14.6} {:>12.6}   ({:.2e}, {:.2e} of the weight)",
        residual[0],
        residual[1],
        residual[0] / w,
        residual[1] / w
    )?;
    writeln!(
        out,
        "  induced velocity m/s  {:>14.6} {:>12.6}",
        ev.induced_velocity_mps[0], ev.induced_velocity_mps[1]
    )?;
    writeln!(out, "  disc area         m2  {:>14.6}", ev.disc_area_m2)?;
    writeln!(out, "  mean power         W  {:>14.6}", ev.power_w)?;
    writeln!(
        out,
        "    aerodynamic      W  {:>14.6}   (the same beat with a massless wing)",
        ev.aerodynamic_power_w
    )?;
    writeln!(
        out,
        "    inertial         W  {:>14.6}   (the rest)",
        ev.inertial_power_w()
    )?;
    writeln!(
        out,
        "  energy budget      W                 (both wings, means over the beat)"
    )?;
    writeln!(
        out,
        "    flight           W  {:>14.6}   (V·Fx: body drag and climb)",
        budget.flight_power_w
    )?;
    writeln!(
        out,
        "    induced          W  {:>14.6}   (-F·v_i)",
        budget.induced_power_w
    )?;
    writeln!(
        out,
        "    profile          W  {:>14.6}   (Σ F_j·U_j)",
        budget.profile_power_w
    )?;
    writeln!(
        out,
        "    aerodynamic work W  {:>14.6}   (signed mean of the {} power's aerodynamic part)",
        budget.aerodynamic_work_w,
        settings.power.name()
    )?;
    writeln!(
        out,
        "    energy deficit   W  {:>14.6}   (flight + induced + profile - work{})",
        budget.energy_deficit_w(),
        if settings.power == wingbeat::physics::PowerMode::Point {
            ": what the point-mass power leaves out"
        } else {
            ": zero to rounding"
        }
    )?;
    Ok(())
}

/// One CSV row per time step (the columns of [`commands::TRACE_COLUMNS`]).
fn write_trace(path: &std::path::Path, rows: &[TraceRow]) -> Result<(), csv::Error> {
    let mut out = csv::Writer::from_path(path)?;
    out.write_record(commands::TRACE_COLUMNS)?;
    for row in rows {
        out.write_record(commands::trace_values(row).map(|v| v.to_string()))?;
    }
    out.flush()?;
    Ok(())
}
