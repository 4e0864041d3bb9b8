//! `wingbeat solve`: the power-optimal wingbeat of one flight condition from many starts.

use crate::cli::args::ConditionArgs;
use clap::Args;
use std::io::Write;
use wingbeat::optimise::{ConditionResult, has_paper_asymmetry, solve_condition};
use wingbeat::options::{ModelOptions, ProblemOptions, SolverOptions};

/// Find the power-optimal wingbeat of one flight condition.
#[derive(Debug, Args)]
pub struct SolveArgs {
    #[command(flatten)]
    condition: ConditionArgs,
    #[command(flatten)]
    problem: ProblemOptions,
    #[command(flatten)]
    solver: SolverOptions,
    #[command(flatten)]
    model: ModelOptions,
    /// Only these start indices (comma-separated), e.g. 0,17,242.
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    starts: Option<Vec<usize>>,
    /// Worker threads (cores) to use.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
}

fn print_human(result: &ConditionResult, out: &mut impl Write) -> std::io::Result<()> {
    writeln!(
        out,
        "Condition: {} m/s, climb {} deg; {} starts",
        result.speed_mps,
        result.climb_deg,
        result.runs.len()
    )?;
    let header = "  power_w  frequency_hz  elevation_deg  pronation_deg  stroke_plane_deg  extension  starts  class";
    match result.global() {
        Some(g) => {
            writeln!(out, "Global solution: {:.4} W", g.power_w)?;
            writeln!(
                out,
                "  frequency {:.4} Hz, elevation amplitude {:.3} deg, pronation amplitude {:.3} deg, stroke plane {:.3} deg, extension amplitude {:.4}",
                g.variables[0], g.variables[1], g.variables[2], g.variables[3], g.variables[4]
            )?;
            let v = &g.variables;
            if !has_paper_asymmetry(v) {
                writeln!(
                    out,
                    "  elevation offset {:.3} deg, pronation offset {:.3} deg, downstroke share {:.4}",
                    v[5], v[6], v[7]
                )?;
            }
            writeln!(
                out,
                "  residual force x {:.2e} N, z {:.2e} N (start {})",
                g.residual_n[0], g.residual_n[1], g.start_index
            )?;
            let e = &g.energy;
            writeln!(
                out,
                "  energy budget: flight {:.4} W + induced {:.4} W + profile {:.4} W = floor {:.4} W; aerodynamic work {:.4} W, deficit {:.4} W",
                e.flight_power_w,
                e.induced_power_w,
                e.profile_power_w,
                e.floor_w(),
                e.aerodynamic_work_w,
                e.energy_deficit_w()
            )?;
            if let Some(short) = e.shortfall_w(g.power_w) {
                writeln!(
                    out,
                    "  The power is {short:.4} W below the energy floor: the paper's point-mass power leaves out the work of the load's moment about the wing's mass point; --power distributed counts it (docs/model.md section 11)."
                )?;
            }
        }
        None => writeln!(out, "No start converged.")?,
    }
    if !result.optima.is_empty() {
        writeln!(out, "\nDistinct optima:\n{header}")?;
        for o in &result.optima {
            let r = &result.runs[o.representative];
            writeln!(
                out,
                "{:>9.4} {:>13.4} {:>14.3} {:>14.3} {:>17.3} {:>10.4} {:>7}  {}",
                o.power_w,
                r.variables[0],
                r.variables[1],
                r.variables[2],
                r.variables[3],
                r.variables[4],
                o.count,
                o.class.name()
            )?;
        }
    }
    let failures = result.failures();
    if failures.is_empty() {
        writeln!(out, "\nEvery start converged.")?;
    } else {
        let text: Vec<String> = failures
            .iter()
            .map(|(r, n)| format!("{} {}", n, r.name()))
            .collect();
        writeln!(out, "\nRuns that did not converge: {}", text.join(", "))?;
    }
    let (evaluations, passes) = result.work();
    writeln!(
        out,
        "Wall time {:.2} s ({} points evaluated: {} value passes, {} gradient passes)",
        result.wall_time_s, evaluations, passes.value, passes.gradient
    )
}

pub fn run(args: SolveArgs) -> anyhow::Result<()> {
    let condition = args.condition.condition()?;
    let (spec, settings) =
        wingbeat::commands::problem(&args.problem, &args.solver, args.starts.as_deref())?;
    crate::cli::sweep::check_threads("--threads", args.threads)?;
    let model = wingbeat::commands::model(&args.model)?;
    let result = solve_condition(
        &model,
        condition,
        &spec,
        &settings,
        args.starts.as_deref(),
        args.threads,
    );
    let mut stdout = std::io::stdout().lock();
    if args.json {
        let json = wingbeat::commands::solve_json(&result, args.condition.climb);
        writeln!(stdout, "{}", serde_json::to_string_pretty(&json)?)?;
        eprintln!("wall time {:.2} s", result.wall_time_s);
    } else {
        print_human(&result, &mut stdout)?;
    }
    Ok(())
}
