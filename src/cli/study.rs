//! `wingbeat study`: numerical studies of the model itself, over `wingbeat::report`.

use crate::cli::sweep::{CliResult, check_threads};
use anyhow::Context;
use clap::{Args, Subcommand};
use std::path::PathBuf;
use wingbeat::physics::Bird;
use wingbeat::report::{discretisation, wake};

/// `study`.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// The optimum against time steps and strips, in both power formulations, at each one's
    /// minimum-power speed and at 6 m/s (a few minutes).
    Discretisation(DiscretisationArgs),
    /// The induced power of beats at 3, 5 and 8 Hz and 10 and 15 m/s by an unsteady vortex
    /// lattice, beside each wake model's (under a minute).
    Wake(WakeArgs),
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
