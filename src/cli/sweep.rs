//! `wingbeat sweep run|status|retry|list`, `wingbeat query` and `wingbeat export`.

use crate::cli::args::UsageError;
use crate::cli::runtime;
use crate::cli::stop::{self, Cause, note, say};
use anyhow::Context;
use clap::{Args, Subcommand};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use wingbeat::commands::{query_cell as cell, write_csv};
use wingbeat::runner::{Progress, RunOptions};
use wingbeat::store::{Location, Store};
use wingbeat::sweep::SweepDefinition;

pub type CliResult = anyhow::Result<()>;

/// The database flag.
#[derive(Debug, Clone, Args)]
pub struct DbArgs {
    /// The database: a SQLite file (PATH or sqlite://PATH) or postgres://USER@HOST/DB (the
    /// password from ~/.pgpass or PGPASSWORD, never on the command line).
    #[arg(long, default_value = "wingbeat.db", value_name = "PATH|URL")]
    pub db: Location,
}

/// Sweeps: expand into jobs, run, inspect, retry.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Expand a sweep file into jobs (or find it expanded) and solve every pending job.
    Run(RunArgs),
    /// Jobs by state, finished conditions, wall time and ETA of each sweep.
    Status {
        /// Only this sweep.
        name: Option<String>,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Put failed jobs back to pending (optionally with other solver settings), then run them.
    Retry(RetryArgs),
    /// Expand a sweep file into jobs without solving (for `worker`s on other machines).
    Expand {
        /// The sweep file (TOML).
        file: PathBuf,
        #[command(flatten)]
        db: DbArgs,
        /// If the stored sweep of this name came from a different definition, delete it and
        /// its results first.
        #[arg(long)]
        replace: bool,
        #[command(flatten)]
        size: SizeArgs,
    },
    /// The sweeps in the database.
    List {
        #[command(flatten)]
        db: DbArgs,
    },
}

/// `sweep run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The sweep file (TOML).
    file: PathBuf,
    #[command(flatten)]
    db: DbArgs,
    /// Solver threads (at most this many cores are used).
    #[arg(long, default_value_t = 2)]
    workers: usize,
    /// If the stored sweep of this name came from a different definition, delete it and its
    /// results, then expand the file anew.
    #[arg(long)]
    replace: bool,
    /// Results per commit at most (commits also happen every 2 s).
    #[arg(long, default_value_t = 64)]
    batch: usize,
    #[command(flatten)]
    size: SizeArgs,
}

/// The largest sweep a command expands.
#[derive(Debug, Clone, Args)]
pub struct SizeArgs {
    /// The most jobs the sweep may have (a larger grid is refused, before anything is written,
    /// with its count and the database it would need).
    #[arg(long, value_name = "JOBS", default_value_t = wingbeat::sweep::file::MAX_JOBS)]
    pub max_jobs: u64,
}

impl SizeArgs {
    /// Reads and validates the sweep file at `path` within this size, printing what reading
    /// it changed (a value given twice, kept once).
    pub fn load(&self, path: &Path) -> Result<SweepDefinition, wingbeat::input::InputError> {
        let definition = wingbeat::sweep::file::load_with(
            path,
            wingbeat::sweep::file::Given {
                max_jobs: Some(self.max_jobs),
                ..Default::default()
            },
        )?;
        for line in &definition.notes {
            note!("note: {line}");
        }
        Ok(definition)
    }
}

/// The exit status of a run that ended with jobs still held by other runners that may be
/// alive: the sweep is unfinished, and nobody here can say it will be.
pub const HELD_ELSEWHERE: i32 = 3;

/// `sweep retry`.
#[derive(Debug, Args)]
pub struct RetryArgs {
    /// The sweep's name.
    name: String,
    #[command(flatten)]
    db: DbArgs,
    /// Only this condition: SPEED or SPEED:CLIMB (m/s, degrees). Repeatable.
    #[arg(long, value_name = "SPEED[:CLIMB]", allow_hyphen_values = true)]
    condition: Vec<String>,
    /// Solver settings to record on the retried jobs (each job's last ones otherwise).
    #[command(flatten)]
    solver: wingbeat::options::SolverOptions,
    /// Also rerun the conditions found infeasible (their failed and skipped jobs), clearing
    /// the finding.
    #[arg(long)]
    infeasible: bool,
    /// Solver threads.
    #[arg(long, default_value_t = 2)]
    workers: usize,
}

/// `query`.
#[derive(Debug, Args)]
pub struct QueryArgs {
    /// One SQL statement (read-only: a statement that writes is refused).
    sql: String,
    #[command(flatten)]
    db: DbArgs,
    /// CSV output.
    #[arg(long, conflicts_with = "json")]
    csv: bool,
    /// JSON output (an array of objects).
    #[arg(long)]
    json: bool,
}

/// `export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The sweep's name.
    name: String,
    #[command(flatten)]
    db: DbArgs,
    /// Write the converged solutions (solutions_view) to this CSV file.
    #[arg(long, value_name = "FILE")]
    csv: PathBuf,
}

/// A thread count given by `flag` (`--workers`, `--threads`, `--cpus-per-task`): 1 to 256.
pub fn check_threads(flag: &str, threads: usize) -> Result<(), UsageError> {
    wingbeat::runner::THREADS
        .check(flag.trim_start_matches('-'), threads as f64)
        .map_err(crate::cli::args::flag_error)
}

pub fn progress_mode() -> Progress {
    if std::io::stderr().is_terminal() {
        Progress::Bar
    } else {
        Progress::Lines
    }
}

/// Expands a validated sweep, saying so when it is new, until `stop` is set: whether its
/// expansion is complete.
pub async fn expand(
    store: &Store,
    definition: &SweepDefinition,
    replace: bool,
    stop: &AtomicBool,
) -> anyhow::Result<wingbeat::store::Expansion> {
    let plan = definition.plan();
    let expansion = store
        .expand_until(&plan, replace, stop)
        .await
        .with_context(|| store.location().to_string())?;
    if expansion.created && expansion.complete {
        let merged = match plan.merged_points() {
            (0, _) => String::new(),
            (n, hovers) => format!(
                " (the grid's {} climb angles at 0 m/s are one hover condition: {n} grid points merged)",
                (n + hovers) / hovers.max(1)
            ),
        };
        say!(
            "expanded sweep `{}`: {} conditions{merged}, {} jobs into {}",
            definition.name,
            plan.condition_count(),
            plan.job_count(),
            store.location()
        );
    }
    Ok(expansion)
}

/// Expands the sweep of `file` into `db` without solving it (`sweep expand`, `slurm
/// submit`), stopping cleanly on a signal.
pub fn expand_only(
    db: &Location,
    definition: &SweepDefinition,
    replace: bool,
    file: &Path,
) -> CliResult {
    let hint = format!("wingbeat sweep expand {} --db {db}", file.display());
    let ended = runtime()?.block_on(async {
        let stop = stop::install();
        Store::writing(db, async |store: &Store| -> anyhow::Result<Ended> {
            let expansion = expand(store, definition, replace, &stop).await?;
            if !expansion.complete {
                return Ok(Ended::Stopped);
            }
            if !expansion.created {
                say!("sweep `{}` is already expanded in {db}", definition.name);
            }
            Ok(Ended::Finished)
        })
        .await
    })?;
    finish(ended, db, &hint)
}

/// How a run ended.
pub enum Ended {
    /// The sweep is finished.
    Finished,
    /// It was asked to stop.
    Stopped,
    /// Other runners, which may be alive, hold these jobs.
    Held(Vec<wingbeat::store::Holder>),
}

async fn run_expanded(
    store: &Store,
    definition: &SweepDefinition,
    sweep_id: i64,
    workers: usize,
    batch: usize,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<Ended> {
    let options = RunOptions {
        workers,
        batch,
        progress: progress_mode(),
        ..Default::default()
    };
    let report =
        wingbeat::commands::run_expanded_sweep(store, definition, sweep_id, &options, stop).await?;
    let (summary, s) = (&report.summary, &report.status);
    let infeasible = match s.conditions_infeasible {
        0 => String::new(),
        1 => format!(
            ", 1 condition infeasible ({} of its jobs skipped)",
            s.skipped
        ),
        n => format!(
            ", {n} conditions infeasible ({} of their jobs skipped)",
            s.skipped
        ),
    };
    let reclaimed = match summary.reclaimed {
        0 => String::new(),
        n => format!(" ({n} of them taken back from runners that had died)"),
    };
    say!(
        "sweep `{}`: this run committed {} converged and {} failed jobs{reclaimed} in {:.1} s; in the database: {} done, {} failed, {} pending, {}/{} conditions finished{infeasible}",
        definition.name,
        summary.done,
        summary.failed,
        summary.wall_time_s,
        s.done,
        s.failed,
        s.pending + s.running,
        s.conditions_finished,
        s.conditions
    );
    if summary.interrupted {
        return Ok(Ended::Stopped);
    }
    if !report.held.is_empty() {
        return Ok(Ended::Held(report.held));
    }
    let retryable = s.failed - s.failed_in_infeasible;
    if retryable > 0 {
        say!(
            "{retryable} jobs of feasible conditions did not converge; `wingbeat sweep retry {}` reruns them",
            definition.name
        );
    }
    print_answer(store, &definition.name, s.conditions).await?;
    Ok(Ended::Finished)
}

/// Says how a run ended, once its store is closed (so that the file is whole), and exits with
/// the status that says so: 0 finished, 128 + the signal for a stop, [`HELD_ELSEWHERE`] for
/// jobs that other runners hold.
pub fn finish(ended: Ended, db: &Location, resume: &str) -> CliResult {
    match ended {
        Ended::Finished => Ok(()),
        Ended::Stopped => {
            let cause = stop::cause().unwrap_or(Cause::Interrupt);
            note!(
                "stopped by {cause}: every job finished so far is committed in {db}, which holds \
                 it whole; the sweep is unfinished: run `{resume}` to resume"
            );
            std::process::exit(cause.exit_status());
        }
        Ended::Held(held) => {
            let who: Vec<String> = held
                .iter()
                .map(|h| match (&h.host, h.pid, h.age_ms) {
                    (Some(host), Some(pid), Some(age)) => format!(
                        "{} jobs by runner {} (pid {pid} on {host}, its heartbeat {} s ago)",
                        h.jobs,
                        h.runner_id,
                        age / 1000
                    ),
                    _ => format!(
                        "{} jobs by runner {}, no longer registered",
                        h.jobs, h.runner_id
                    ),
                })
                .collect();
            note!(
                "the sweep is unfinished: {} are still running, and those runners may be alive \
                 (a runner's jobs are taken back once its process is gone from this host or its \
                 heartbeat is older than {} s); run `{resume}` again once they have finished, or \
                 after that, to take them back",
                who.join("; "),
                RunOptions::default().stale_after.as_secs()
            );
            std::process::exit(HELD_ELSEWHERE);
        }
    }
}

/// The answer after a run: the global solution of each finished condition (for a small sweep;
/// for a large one, the query that lists them), and where its power falls below the energy
/// floor (flight + induced + profile), how far.
async fn print_answer(store: &Store, name: &str, conditions: i64) -> CliResult {
    const SHOWN: i64 = 25;
    if conditions > SHOWN {
        say!(
            "global solutions: wingbeat query \"SELECT * FROM global_solutions WHERE sweep = '{name}'\""
        );
        say!(
            "infeasible conditions: wingbeat query \"SELECT speed_mps, climb_deg, infeasible_reason FROM conditions c JOIN sweeps s ON s.id = c.sweep_id WHERE s.name = '{name}' AND infeasible_reason IS NOT NULL\""
        );
        return Ok(());
    }
    for (speed, climb, parameters, reason) in store.infeasible_conditions(name).await? {
        let parameters = if parameters.is_empty() {
            String::new()
        } else {
            format!(" ({parameters})")
        };
        say!("infeasible: {speed} m/s, climb {climb} deg{parameters}: {reason}");
    }
    let globals = store.globals_with_parameters(name).await?;
    if globals.is_empty() {
        return Ok(());
    }
    let columns = [
        "speed_mps",
        "climb_deg",
        "power_w",
        "frequency_hz",
        "elevation_deg",
        "pronation_deg",
        "stroke_plane_deg",
        "extension",
        "floor_w",
    ]
    .map(String::from);
    let round = |x: f64, places: i32| {
        let scale = 10f64.powi(places);
        serde_json::json!((x * scale).round() / scale)
    };
    let mut below = Vec::new();
    let rows: Vec<Vec<serde_json::Value>> = globals
        .iter()
        .map(|(_, g)| {
            let budget = g.values.budget();
            if let Some(short) = budget.and_then(|b| b.shortfall_w(g.values.power_w)) {
                below.push(format!(
                    "{} m/s, climb {} deg by {short:.2} W",
                    g.speed_mps, g.climb_deg
                ));
            }
            let v = g.variables();
            vec![
                round(g.speed_mps, 1),
                round(g.climb_deg, 1),
                round(g.values.power_w, 4),
                round(v[0], 3),
                round(v[1], 2),
                round(v[2], 2),
                round(v[3], 2),
                round(v[4], 4),
                budget.map_or(serde_json::Value::Null, |b| round(b.floor_w(), 4)),
            ]
        })
        .collect();
    say!(
        "\nGlobal solution of each condition (W, Hz, degrees; floor_w = flight + induced + profile power):"
    );
    let mut table = Vec::new();
    print_table(&columns, &rows, &mut table)?;
    say!("{}", String::from_utf8_lossy(&table).trim_end());
    if !below.is_empty() {
        say!(
            "Power below the energy floor at {}: the paper's point-mass power leaves out the work of the load's \
             moment about the wing's mass point; power = \"distributed\" counts it (docs/model.md section 11).",
            below.join("; ")
        );
    }
    Ok(())
}

/// `wingbeat sweep ...`.
pub fn run(command: SweepCommand) -> CliResult {
    match command {
        SweepCommand::Run(args) => run_sweep(args),
        SweepCommand::Expand {
            file,
            db,
            replace,
            size,
        } => {
            let definition = size.load(&file)?;
            expand_only(&db.db, &definition, replace, &file)
        }
        SweepCommand::Retry(args) => retry(args),
        SweepCommand::Status { name, db } => status(name, db),
        SweepCommand::List { db } => list(db),
    }
}

/// `wingbeat sweep run`.
fn run_sweep(args: RunArgs) -> CliResult {
    check_threads("--workers", args.workers)?;
    if !(1..=10_000).contains(&args.batch) {
        return Err(UsageError(format!(
            "invalid value for --batch: {}; allowed 1 to 10000",
            args.batch
        ))
        .into());
    }
    // Everything is validated, and the grid counted, before the database is touched.
    let definition = args.size.load(&args.file)?;
    let hint = format!(
        "wingbeat sweep run {} --db {}",
        args.file.display(),
        args.db.db
    );
    let ended = runtime()?.block_on(async {
        let stop = stop::install();
        Store::writing(
            &args.db.db,
            async |store: &Store| -> anyhow::Result<Ended> {
                let expansion = expand(store, &definition, args.replace, &stop).await?;
                if !expansion.complete {
                    return Ok(Ended::Stopped);
                }
                run_expanded(
                    store,
                    &definition,
                    expansion.sweep.id,
                    args.workers,
                    args.batch,
                    stop,
                )
                .await
            },
        )
        .await
    })?;
    finish(ended, &args.db.db, &hint)
}

/// `wingbeat sweep retry`.
fn retry(args: RetryArgs) -> CliResult {
    check_threads("--workers", args.workers)?;
    let request = wingbeat::commands::RetryRequest {
        conditions: args
            .condition
            .iter()
            .map(|text| parse_condition(text))
            .collect::<Result<_, _>>()?,
        solver: args.solver.clone(),
        infeasible: args.infeasible,
    };
    let hint = format!("wingbeat sweep retry {} --db {}", args.name, args.db.db);
    let ended = runtime()?.block_on(async {
        let stop = stop::install();
        Store::writing(
            &args.db.db,
            async |store: &Store| -> anyhow::Result<Ended> {
                let (definition, sweep_id, count) =
                    wingbeat::commands::retry_failed(store, &args.name, &request).await?;
                say!(
                    "{count} failed jobs of `{}` back to pending, each from its start moved by a new perturbation (recorded in jobs.solver_json)",
                    args.name
                );
                let batch = RunOptions::default().batch;
                run_expanded(store, &definition, sweep_id, args.workers, batch, stop).await
            },
        )
        .await
    })?;
    finish(ended, &args.db.db, &hint)
}

/// `wingbeat sweep status`.
fn status(name: Option<String>, db: DbArgs) -> CliResult {
    runtime()?.block_on(Store::reading(&db.db, async |store: &Store| -> CliResult {
        // A damaged file's tallies may still read whole: it is said to be damaged.
        store
            .refuse_if_damaged(wingbeat::store::QUERY_CHECK_LIMIT_BYTES)
            .await?;
        let statuses = store.status(name.as_deref()).await?;
        if statuses.is_empty() {
            return Err(UsageError(match name {
                Some(n) => format!("no sweep `{n}` in {}", db.db),
                None => format!("no sweeps in {}", db.db),
            })
            .into());
        }
        print_status(&statuses, &mut std::io::stdout().lock())?;
        Ok(())
    }))
}

/// `wingbeat sweep list`.
fn list(db: DbArgs) -> CliResult {
    runtime()?.block_on(Store::reading(&db.db, async |store: &Store| -> CliResult {
        let columns = ["name", "program_version", "conditions", "jobs", "hash"].map(String::from);
        let rows: Vec<Vec<serde_json::Value>> = store
            .sweep_listing()
            .await?
            .into_iter()
            .map(|s| {
                let hash: String = s.definition_hash.chars().take(12).collect();
                vec![
                    s.name.into(),
                    s.program_version.into(),
                    s.conditions.into(),
                    s.jobs.into(),
                    hash.into(),
                ]
            })
            .collect();
        print_table(&columns, &rows, &mut std::io::stdout().lock())?;
        Ok(())
    }))
}

/// `sweep status`'s table: jobs by state, conditions finished and found infeasible, wall time
/// and ETA.
fn print_status(
    statuses: &[wingbeat::store::SweepStatus],
    out: &mut impl Write,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<24} {:>8} {:>8} {:>8} {:>8} {:>8} {:>13} {:>10} {:>10} {:>10}",
        "sweep",
        "pending",
        "running",
        "done",
        "failed",
        "skipped",
        "conditions",
        "infeasible",
        "wall_s",
        "eta_s"
    )?;
    for s in statuses {
        let finished = s.done + s.failed + s.skipped;
        let left = s.pending + s.running;
        let eta = if finished > 0 && s.wall_time_s > 0.0 && left > 0 {
            format!("{:.0}", left as f64 * s.wall_time_s / finished as f64)
        } else {
            "-".to_string()
        };
        writeln!(
            out,
            "{:<24} {:>8} {:>8} {:>8} {:>8} {:>8} {:>13} {:>10} {:>10.1} {:>10}",
            s.name,
            s.pending,
            s.running,
            s.done,
            s.failed,
            s.skipped,
            format!("{}/{}", s.conditions_finished, s.conditions),
            s.conditions_infeasible,
            s.wall_time_s,
            eta
        )?;
        if !s.expanded {
            writeln!(
                out,
                "  its expansion is not finished: `sweep run` or `sweep expand` of its file finishes it"
            )?;
        }
    }
    Ok(())
}

/// `--condition SPEED[:CLIMB]`.
fn parse_condition(text: &str) -> Result<(f64, f64), UsageError> {
    let (speed, climb) = match text.split_once(':') {
        Some((v, c)) => (v.trim().parse::<f64>(), c.trim().parse::<f64>()),
        None => (text.trim().parse::<f64>(), Ok(0.0)),
    };
    match (speed, climb) {
        (Ok(speed), Ok(climb)) => Ok((speed, climb)),
        _ => Err(UsageError(format!(
            "invalid value for --condition: `{text}`; expected SPEED or SPEED:CLIMB"
        ))),
    }
}

fn print_table(
    columns: &[String],
    rows: &[Vec<serde_json::Value>],
    out: &mut impl Write,
) -> std::io::Result<()> {
    let cells: Vec<Vec<String>> = rows.iter().map(|r| r.iter().map(cell).collect()).collect();
    let widths: Vec<usize> = (0..columns.len())
        .map(|i| {
            cells
                .iter()
                .map(|r| r[i].len())
                .chain([columns[i].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |values: Vec<&str>| {
        values
            .iter()
            .zip(&widths)
            .map(|(v, w)| format!("{v:<w$}"))
            .collect::<Vec<_>>()
            .join("  ")
            .trim_end()
            .to_string()
    };
    writeln!(
        out,
        "{}",
        line(columns.iter().map(String::as_str).collect())
    )?;
    for r in &cells {
        writeln!(out, "{}", line(r.iter().map(String::as_str).collect()))?;
    }
    Ok(())
}

/// `wingbeat query`.
pub fn query(args: QueryArgs) -> CliResult {
    runtime()?.block_on(async {
        let (columns, rows) =
            wingbeat::commands::read_only_query(&args.db.db, &args.sql, &[]).await?;
        let mut out = std::io::stdout().lock();
        if args.csv {
            write_csv(&columns, &rows, &mut out)?;
        } else if args.json {
            let objects: Vec<serde_json::Value> = rows
                .iter()
                .map(|r| {
                    serde_json::Value::Object(
                        columns.iter().cloned().zip(r.iter().cloned()).collect(),
                    )
                })
                .collect();
            writeln!(out, "{}", serde_json::to_string_pretty(&objects)?)?;
        } else {
            print_table(&columns, &rows, &mut out)?;
        }
        Ok(())
    })
}

/// `wingbeat export`.
pub fn export(args: ExportArgs) -> CliResult {
    runtime()?.block_on(Store::reading(
        &args.db.db,
        async |store: &Store| -> CliResult {
            if store.find_sweep(&args.name).await?.is_none() {
                return Err(
                    UsageError(format!("no sweep `{}` in {}", args.name, args.db.db)).into(),
                );
            }
            let (columns, rows) = store.export_solutions(&args.name).await?;
            let file = std::io::BufWriter::new(
                std::fs::File::create(&args.csv)
                    .with_context(|| format!("--csv {}", args.csv.display()))?,
            );
            write_csv(&columns, &rows, file)?;
            println!(
                "{} solutions of `{}` written to {}",
                rows.len(),
                args.name,
                args.csv.display()
            );
            Ok(())
        },
    ))
}
