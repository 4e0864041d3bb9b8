//! `wingbeat eval`: one wingbeat at one flight condition.

use crate::cli::args::{ConditionArgs, ModelArgs, UsageError, flag_error};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use wingbeat::optimise::Variable;
use wingbeat::physics::{TraceRow, Wingbeat};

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
    model: ModelArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Write one CSV row per time step to FILE.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
}

pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let condition = args.condition.condition()?;
    let values = [
        args.frequency,
        args.elevation_amplitude,
        args.pronation_amplitude,
        args.stroke_plane,
        args.extension_amplitude,
    ];
    for (variable, value) in Variable::ALL.into_iter().zip(values) {
        variable
            .physical_limit()
            .check(variable.name(), value)
            .map_err(flag_error)?;
    }
    let model = args.model.model()?;
    let wingbeat = Wingbeat::from_degrees(
        args.frequency,
        args.elevation_amplitude,
        args.pronation_amplitude,
        args.stroke_plane,
        args.extension_amplitude,
    );
    let trace = model.trace(&condition, &wingbeat);
    let (ev, budget, rows) = (&trace.evaluation, &trace.budget, &trace.rows);
    if let Some(path) = &args.trace {
        write_trace(path, rows)
            .map_err(|e| UsageError(format!("--trace {}: cannot write: {e}", path.display())))?;
    }
    let settings = model.settings();
    let residual = ev.residual_n();
    let mut stdout = std::io::stdout().lock();
    if args.json {
        let json = serde_json::json!({
            "speed_mps": condition.speed_mps,
            "climb_deg": args.condition.climb,
            "frequency_hz": args.frequency,
            "elevation_amplitude_deg": args.elevation_amplitude,
            "pronation_amplitude_deg": args.pronation_amplitude,
            "stroke_plane_deg": args.stroke_plane,
            "extension_amplitude": args.extension_amplitude,
            "power_mode": settings.power.name(),
            "induced_mode": settings.induced.name(),
            "required_force_n": ev.required_force_n,
            "mean_force_n": ev.mean_force_n,
            "residual_n": residual,
            "induced_velocity_mps": ev.induced_velocity_mps,
            "disc_area_m2": ev.disc_area_m2,
            "power_w": ev.power_w,
            "aerodynamic_power_w": ev.aerodynamic_power_w,
            "inertial_power_w": ev.inertial_power_w(),
            "min_hand_clearance_m": ev.min_hand_clearance_m,
            "flight_power_w": budget.flight_power_w,
            "induced_power_w": budget.induced_power_w,
            "profile_power_w": budget.profile_power_w,
            "aerodynamic_work_w": budget.aerodynamic_work_w,
            "energy_deficit_w": budget.energy_deficit_w(),
        });
        writeln!(stdout, "{}", serde_json::to_string_pretty(&json)?)?;
    } else {
        let w = model.bird().weight_n();
        writeln!(
            stdout,
            "{} at {} m/s, climb {} deg ({} power, {} induced velocity, N={}, J={})",
            model.bird().name,
            condition.speed_mps,
            args.condition.climb,
            settings.power.name(),
            settings.induced.name(),
            settings.time_steps,
            settings.strips
        )?;
        writeln!(
            stdout,
            "                          x (along path)   z (normal)"
        )?;
        writeln!(
            stdout,
            "  required force     N  {:>14.6} {:>12.6}",
            ev.required_force_n[0], ev.required_force_n[1]
        )?;
        writeln!(
            stdout,
            "  mean force         N  {:>14.6} {:>12.6}",
            ev.mean_force_n[0], ev.mean_force_n[1]
        )?;
        writeln!(
            stdout,
            "  residual           N  {:>14.6} {:>12.6}   ({:.2e}, {:.2e} of the weight)",
            residual[0],
            residual[1],
            residual[0] / w,
            residual[1] / w
        )?;
        writeln!(
            stdout,
            "  induced velocity m/s  {:>14.6} {:>12.6}",
            ev.induced_velocity_mps[0], ev.induced_velocity_mps[1]
        )?;
        writeln!(stdout, "  disc area         m2  {:>14.6}", ev.disc_area_m2)?;
        writeln!(stdout, "  mean power         W  {:>14.6}", ev.power_w)?;
        writeln!(
            stdout,
            "    aerodynamic      W  {:>14.6}   (the same beat with a massless wing)",
            ev.aerodynamic_power_w
        )?;
        writeln!(
            stdout,
            "    inertial         W  {:>14.6}   (the rest)",
            ev.inertial_power_w()
        )?;
        writeln!(
            stdout,
            "  energy budget      W                 (both wings, means over the beat)"
        )?;
        writeln!(
            stdout,
            "    flight           W  {:>14.6}   (V·Fx: body drag and climb)",
            budget.flight_power_w
        )?;
        writeln!(
            stdout,
            "    induced          W  {:>14.6}   (-F·v_i)",
            budget.induced_power_w
        )?;
        writeln!(
            stdout,
            "    profile          W  {:>14.6}   (Σ F_j·U_j)",
            budget.profile_power_w
        )?;
        writeln!(
            stdout,
            "    aerodynamic work W  {:>14.6}   (signed mean of the {} power's aerodynamic part)",
            budget.aerodynamic_work_w,
            settings.power.name()
        )?;
        writeln!(
            stdout,
            "    energy deficit   W  {:>14.6}   (flight + induced + profile - work{})",
            budget.energy_deficit_w(),
            if settings.power == wingbeat::physics::PowerMode::Point {
                ": what the point-mass power leaves out"
            } else {
                ": zero to rounding"
            }
        )?;
        if let Some(path) = &args.trace {
            writeln!(stdout, "  trace: {} rows in {}", rows.len(), path.display())?;
        }
    }
    Ok(())
}

/// The columns of `--trace`, in order.
pub const TRACE_COLUMNS: [&str; 15] = [
    "phase",
    "elevation_deg",
    "pronation_deg",
    "stroke_plane_deg",
    "extension",
    "circumduction_deg",
    "power_w",
    "force_x_n",
    "force_y_n",
    "force_z_n",
    "tip_x_m",
    "tip_y_m",
    "tip_z_m",
    "alpha_three_quarter_span_deg",
    "profile_power_w",
];

/// One CSV row per time step (the columns of [`TRACE_COLUMNS`]).
fn write_trace(path: &std::path::Path, rows: &[TraceRow]) -> Result<(), csv::Error> {
    let mut out = csv::Writer::from_path(path)?;
    out.write_record(TRACE_COLUMNS)?;
    for r in rows {
        let values = [
            r.phase,
            r.elevation_deg,
            r.pronation_deg,
            r.stroke_plane_deg,
            r.extension,
            r.circumduction_deg,
            r.power_w,
            r.force_n[0],
            r.force_n[1],
            r.force_n[2],
            r.tip_m[0],
            r.tip_m[1],
            r.tip_m[2],
            r.alpha_three_quarter_span_deg,
            r.profile_power_w,
        ];
        out.write_record(values.map(|v| v.to_string()))?;
    }
    out.flush()?;
    Ok(())
}
