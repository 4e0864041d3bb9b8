//! `wingbeat study`: numerical studies of the model itself, over `wingbeat::report`.

use crate::cli::sweep::{CliResult, check_threads};
use anyhow::Context;
use clap::{Args, Subcommand};
use std::path::PathBuf;
use wingbeat::physics::Bird;
use wingbeat::report::{continuation, discretisation, wake};
use wingbeat::sweep::continuation::ContinuationDesign;

/// `study`.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// The optimum against time steps and strips, in both power formulations, at each one's
    /// minimum-power speed and at 6 m/s (a few minutes).
    Discretisation(DiscretisationArgs),
    /// The induced power of beats at 3, 5 and 8 Hz and 10 and 15 m/s by an unsteady vortex
    /// lattice, beside each wake model's (under a minute).
    Wake(WakeArgs),
    /// The continuation start design against the full 243-start design on a speed by climb
    /// grid: the share of conditions with the same global optimum, every miss, and the
    /// evaluations of each (about ten minutes on the default grid and 2 cores).
    Continuation(ContinuationArgs),
}

/// `study continuation`.
#[derive(Debug, Args)]
pub struct ContinuationArgs {
    /// The speeds, m/s: FROM,TO,STEP.
    #[arg(long, default_value = "0,30,2", value_name = "FROM,TO,STEP", value_parser = parse_range)]
    speed_mps: (f64, f64, f64),
    /// The climb angles, degrees: FROM,TO,STEP.
    #[arg(long, default_value = "-60,60,20", value_name = "FROM,TO,STEP", value_parser = parse_range, allow_hyphen_values = true)]
    climb_deg: (f64, f64, f64),
    /// The coarse lattice's stride, grid points (a power of two).
    #[arg(long, default_value_t = ContinuationDesign::default().stride)]
    stride: usize,
    /// The most parents' optima a finer condition starts from.
    #[arg(long, default_value_t = ContinuationDesign::default().seeds)]
    seeds: usize,
    /// Space-filling starts besides.
    #[arg(long, default_value_t = ContinuationDesign::default().space_filling)]
    space_filling: usize,
    /// Space-filling starts at a mode switch, in their place.
    #[arg(long, default_value_t = ContinuationDesign::default().switch_space_filling)]
    switch_space_filling: usize,
    /// The Markdown file to write.
    #[arg(long, default_value = "report/continuation.md", value_name = "FILE")]
    out: PathBuf,
    /// Worker threads (cores) to use.
    #[arg(long, default_value_t = 2)]
    threads: usize,
}

/// `FROM,TO,STEP` with `STEP > 0` and `FROM <= TO`.
fn parse_range(text: &str) -> Result<(f64, f64, f64), String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("`{text}`: {e}; give FROM,TO,STEP"))?;
    match values[..] {
        [from, to, step] if step > 0.0 && from <= to && from.is_finite() && to.is_finite() => {
            Ok((from, to, step))
        }
        _ => Err(format!(
            "`{text}`: give FROM,TO,STEP with FROM <= TO and STEP > 0"
        )),
    }
}

/// `study wake`.
#[derive(Debug, Args)]
pub struct WakeArgs {
    /// Worker threads (cores) for the beats' solves.
    #[arg(long, default_value_t = 2)]
    threads: usize,
}

/// `study discretisation`.
#[derive(Debug, Args)]
pub struct DiscretisationArgs {
    /// The Markdown file to write.
    #[arg(long, default_value = "report/discretisation.md", value_name = "FILE")]
    out: PathBuf,
    /// Start levels per variable (3 gives 243 starts).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=5))]
    levels: u8,
    /// Worker threads (cores) to use.
    #[arg(long, default_value_t = 2)]
    threads: usize,
}

/// `wingbeat study ...`.
pub fn run(command: StudyCommand) -> CliResult {
    let args = match command {
        StudyCommand::Discretisation(args) => args,
        StudyCommand::Wake(args) => return run_wake(args),
        StudyCommand::Continuation(args) => return run_continuation(args),
    };
    check_threads("--threads", args.threads)?;
    let cases = discretisation::study(
        usize::from(args.levels),
        args.threads,
        &mut |power, speed, cell| {
            let (n, j) = cell.nj;
            let optimum = cell
                .optimum
                .as_ref()
                .map_or("no optimum".to_string(), |o| format!("{:.5} W", o.power_w));
            eprintln!(
                "{} power, {speed} m/s, N {n}, J {j}: {optimum} in {:.1} s",
                power.name(),
                cell.solve_s
            )
        },
    );
    let text = discretisation::markdown(&cases, Bird::pigeon().weight_n());
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).with_context(|| format!("--out {}", parent.display()))?;
    }
    std::fs::write(&args.out, text).with_context(|| format!("--out {}", args.out.display()))?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// `wingbeat study wake`: prints the table.
fn run_wake(args: WakeArgs) -> CliResult {
    check_threads("--threads", args.threads)?;
    let rows = wake::study(args.threads, &mut |row| match &row.lattice {
        Some(lattice) => eprintln!(
            "{} m/s, {:.0} Hz: lattice {:.3} W, mean force x {:.3} N z {:.3} N, in {:.1} s ({} steps a beat)",
            row.speed_mps,
            row.wingbeat.frequency_hz,
            lattice.power_w,
            row.lattice_thrust_n,
            lattice.vertical_force_n,
            row.lattice_s,
            row.lattice_steps
        ),
        None => eprintln!(
            "{} m/s, {:.0} Hz: the lattice did not run (advance ratio below 1) or diverged",
            row.speed_mps, row.wingbeat.frequency_hz
        ),
    });
    print!("{}", wake::markdown(&rows));
    Ok(())
}

/// `wingbeat study continuation`: writes the comparison.
fn run_continuation(args: ContinuationArgs) -> CliResult {
    check_threads("--threads", args.threads)?;
    let design = ContinuationDesign {
        stride: args.stride,
        seeds: args.seeds,
        space_filling: args.space_filling,
        switch_space_filling: args.switch_space_filling,
    };
    design.validate().map_err(|e| {
        anyhow::anyhow!(
            "--{}: {}",
            e.key.trim_start_matches("continuation_").replace('_', "-"),
            e.message
        )
    })?;
    let grid = continuation::StudyGrid::stepped(args.speed_mps, args.climb_deg);
    let rows = continuation::study(&grid, &design, args.threads, &mut |row| {
        eprintln!(
            "{} m/s, {} deg, level {} ({}): full {} in {} evaluations, continuation {} in {}",
            row.speed_mps,
            row.climb_deg,
            row.level,
            row.kind.name(),
            row.full.watts(),
            row.full.evaluations,
            row.continuation.watts(),
            row.continuation.evaluations
        )
    });
    let text = continuation::markdown(&grid, &design, &rows);
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).with_context(|| format!("--out {}", parent.display()))?;
    }
    std::fs::write(&args.out, text).with_context(|| format!("--out {}", args.out.display()))?;
    println!("wrote {}", args.out.display());
    Ok(())
}
