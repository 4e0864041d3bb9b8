//! `wingbeat solve`: the power-optimal wingbeat of one flight condition from many starts.

use crate::cli::args::{ConditionArgs, ModelArgs, UsageError};
use clap::Args;
use std::io::Write;
use wingbeat::optimise::variables::UNBOUNDED_FREQUENCY_CEILING_HZ;
use wingbeat::optimise::{ConditionResult, ProblemSpec, SolverSettings, Variable, solve_condition};

/// Problem options shared by `solve` and (as keys) sweep files.
#[derive(Debug, Clone, Args)]
pub struct ProblemArgs {
    /// Start levels per free variable (3 gives 3^5 = 243 starts, 2 gives 32).
    #[arg(long, default_value_t = 3)]
    levels: usize,
    /// Only these start indices (comma-separated), e.g. 0,17,242.
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    starts: Option<Vec<usize>>,
    /// Fix a variable, e.g. extension_amplitude=0.25 (user units: Hz, degrees). Repeatable.
    #[arg(long, value_name = "NAME=VALUE")]
    fix: Vec<String>,
    /// Override a bound, e.g. frequency_hz=3:9.4 (user units). Repeatable.
    #[arg(long, value_name = "NAME=LO:HI", allow_hyphen_values = true)]
    bound: Vec<String>,
    /// Remove the frequency ceiling (the paper's unbounded hover test).
    #[arg(long)]
    no_frequency_ceiling: bool,
    /// Impose the wing-intersection constraint (no hand strip crosses the mid-plane).
    #[arg(long, overrides_with = "no_intersection")]
    intersection: bool,
    /// Do not impose it (the default, as in the paper).
    #[arg(long, overrides_with = "intersection")]
    no_intersection: bool,
    /// Solver: SLSQP accuracy (scaled units).
    #[arg(long, default_value_t = SolverSettings::default().accuracy)]
    accuracy: f64,
    /// Solver: most evaluations per start.
    #[arg(long, default_value_t = SolverSettings::default().max_evaluations)]
    max_evaluations: u32,
    /// Solver: further runs for a start that does not converge, each from its final point
    /// pulled halfway toward the centre of the box (0 for a single run).
    #[arg(long, default_value_t = SolverSettings::default().restarts)]
    restarts: u32,
}

fn parse_variable(flag: &str, name: &str) -> Result<Variable, UsageError> {
    Variable::parse(name.trim()).ok_or_else(|| {
        let names: Vec<&str> = Variable::ALL.iter().map(|v| v.key()).collect();
        UsageError(format!(
            "invalid value for {flag}: unknown variable `{name}`; allowed: {}",
            names.join(", ")
        ))
    })
}

impl ProblemArgs {
    /// The problem and solver settings, validated.
    pub fn spec(&self) -> Result<(ProblemSpec, SolverSettings), UsageError> {
        let mut spec = ProblemSpec {
            levels: self.levels,
            intersection: self.intersection && !self.no_intersection,
            ..Default::default()
        };
        if self.no_frequency_ceiling {
            spec.upper[0] = UNBOUNDED_FREQUENCY_CEILING_HZ;
        }
        for text in &self.bound {
            let (name, range) = text.split_once('=').ok_or_else(|| {
                UsageError(format!(
                    "invalid value for --bound: `{text}`; expected NAME=LO:HI"
                ))
            })?;
            let v = parse_variable("--bound", name)?;
            let (lo, hi) = range.split_once(':').ok_or_else(|| {
                UsageError(format!(
                    "invalid value for --bound: `{text}`; expected NAME=LO:HI"
                ))
            })?;
            let parse = |s: &str| {
                s.trim().parse::<f64>().map_err(|_| {
                    UsageError(format!("invalid value for --bound: `{s}` is not a number"))
                })
            };
            spec.lower[v.index()] = parse(lo)?;
            spec.upper[v.index()] = parse(hi)?;
        }
        for text in &self.fix {
            let (name, value) = text.split_once('=').ok_or_else(|| {
                UsageError(format!(
                    "invalid value for --fix: `{text}`; expected NAME=VALUE"
                ))
            })?;
            let v = parse_variable("--fix", name)?;
            spec.fixed[v.index()] = Some(value.trim().parse().map_err(|_| {
                UsageError(format!(
                    "invalid value for --fix: `{value}` is not a number"
                ))
            })?);
        }
        spec.validate()
            .map_err(|e| UsageError(format!("invalid problem: {e}")))?;
        if let Some(starts) = &self.starts {
            let count = spec.start_count();
            if let Some(bad) = starts.iter().find(|&&i| i >= count) {
                return Err(UsageError(format!(
                    "invalid value for --starts: {bad}; allowed 0 to {} ({count} starts)",
                    count - 1
                )));
            }
        }
        let settings = SolverSettings {
            accuracy: self.accuracy,
            max_evaluations: self.max_evaluations,
            restarts: self.restarts,
            ..Default::default()
        };
        crate::cli::args::check_solver_flags(&settings)?;
        Ok((spec, settings))
    }
}

/// Find the power-optimal wingbeat of one flight condition.
#[derive(Debug, Args)]
pub struct SolveArgs {
    #[command(flatten)]
    condition: ConditionArgs,
    #[command(flatten)]
    problem: ProblemArgs,
    #[command(flatten)]
    model: ModelArgs,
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
    let (spec, settings) = args.problem.spec()?;
    if !(1..=256).contains(&args.threads) {
        return Err(UsageError(format!(
            "invalid value for --threads: {}; allowed 1 to 256",
            args.threads
        ))
        .into());
    }
    let model = args.model.model()?;
    let result = solve_condition(
        &model,
        condition,
        &spec,
        &settings,
        args.problem.starts.as_deref(),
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
